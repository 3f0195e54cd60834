"""The multi-platform FMUs of `fmu-build --all-platforms` (scripts/platforms.sh), FMI 2.0 and
FMI 3.0 (each test runs on both unless its name says otherwise):

- every platform binary in each FMU, within the size budget, listed in the documentation;
- the Linux binary needs at most glibc 2.17 (objdump), carries no debug information;
- each binary exports exactly its version's functions, read with other tools than fmu-build's
  own check (binutils objdump for ELF and PE, llvm-nm for the Mach-O slices), against the list
  in FMPy's copy of the standard's fmi2Functions.h / fmi3Functions.h;
- FMI 2.0's darwin64 is universal (llvm-lipo -info), FMI 3.0 has one thin library per
  architecture; every Mach-O links only libSystem (llvm-objdump) and the arm64 code is signed;
- ARM64 Linux (FMI 3.0 only) runs under qemu-user: the same master, compiled by zig for
  aarch64 against glibc 2.17, gives the x86_64 library's outputs;
- Windows runs under Wine: a C master (tests/platform/master.c, with -DFMI3 for FMI 3.0)
  compiled with mingw and with gcc gives the same outputs from the Windows DLL as from the
  Linux library, and a state serialized by the Linux library continues in the Windows one;
- fmu-build's binary check rejects a library with an extra export, `--all-platforms` without a
  tool names the package, and a failed build leaves no FMU.

The existing suites run on the same FMUs, so on the glibc 2.17 linux64 binary.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import supported_platforms

from conftest import MODEL_IDS, REPO, SYSTEMS, fmi_function_names, fmu_file, variables

# The binaries of each version's FMU: folder -> file extension.
FOLDERS = {
    2: {"linux64": "so", "win64": "dll", "darwin64": "dylib"},
    3: {"x86_64-linux": "so", "x86_64-windows": "dll", "x86_64-darwin": "dylib",
        "aarch64-darwin": "dylib", "aarch64-linux": "so"},
}
# ARM64 Linux (FMI 3.0 only) runs under qemu-user with Debian's ARM64 glibc.
ARM_LINUX = "aarch64-linux"
QEMU = "qemu-aarch64"
ARM_SYSROOT = Path("/usr/aarch64-linux-gnu")
ZIG_PYTHON = REPO / "target" / "cross-tools" / "bin" / "python"
LINUX = {2: "linux64", 3: "x86_64-linux"}
WINDOWS = {2: "win64", 3: "x86_64-windows"}
# (folder, architecture) of every Mach-O slice: FMI 2.0 has one universal library.
DARWIN = {2: [("darwin64", "x86_64"), ("darwin64", "arm64")],
          3: [("x86_64-darwin", "x86_64"), ("aarch64-darwin", "arm64")]}
VERSIONS = pytest.mark.parametrize("fmi", [2, 3])
WINE = "/usr/lib/wine/wine64"
MINGW_GCC = "x86_64-w64-mingw32-gcc"
FMU_BUILD = REPO / "target" / "release" / "fmu-build"
MASTER_SRC = REPO / "tests" / "platform"
# The budget for one FMU with all platforms.
MAX_FMU_BYTES = 2.5e6


def run(cmd, **kw):
    kw.setdefault("capture_output", True)
    kw.setdefault("text", True)
    kw.setdefault("timeout", 600)
    return subprocess.run([str(c) for c in cmd], **kw)


def tool(name: str, package: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is missing: install the Debian package {package} "
                    "(bash scripts/platforms.sh --with-wine does)")
    return path


_TMP = Path(tempfile.mkdtemp(prefix="motion-stage-platforms-"))


def binary(system: str, folder: str, fmi: int = 2) -> Path:
    """The binary in `folder` of the FMU, extracted into a temporary folder."""
    mid = MODEL_IDS[system]
    name = f"binaries/{folder}/{mid}.{FOLDERS[fmi][folder]}"
    out = _TMP / f"{system}{fmi}" / name
    if not out.exists():
        with zipfile.ZipFile(fmu_file(system, fmi)) as z:
            if name not in z.namelist():
                pytest.fail(f"{fmu_file(system, fmi)} has no {name}: build the FMUs with "
                            "`bash scripts/platforms.sh` (fmu-build --all-platforms)")
            z.extract(name, _TMP / f"{system}{fmi}")
    return out


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_each_fmu_carries_every_platform_within_budget(system, fmi):
    path = fmu_file(system, fmi)
    mid = MODEL_IDS[system]
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        html = z.read("documentation/index.html").decode()
    want = {f"binaries/{p}/{mid}.{e}" for p, e in FOLDERS[fmi].items()}
    assert {n for n in names if n.startswith("binaries/")} == want, sorted(names)
    # FMPy's own reading of the archive's platforms (FMI 2.0's names, for FMI 3.0 as well).
    assert set(supported_platforms(str(path))) >= set(FOLDERS[2])
    assert path.stat().st_size <= MAX_FMU_BYTES, path.stat().st_size
    section = html[html.index('id="platforms"'):]
    for p in FOLDERS[fmi]:
        assert f"binaries/{p}" in section, p


def glibc_versions(so: Path, arm: bool = False) -> list[tuple[int, ...]]:
    out = dynamic_symbols(so, arm)
    return sorted({tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", out)})


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_linux64_needs_at_most_glibc_2_17_and_has_no_debug_info(system, fmi):
    so = binary(system, LINUX[fmi], fmi)
    versions = glibc_versions(so)
    assert versions, "no GLIBC symbol versions found: not a glibc-linked library?"
    assert max(versions) <= (2, 17), versions
    sections = run([tool("readelf", "binutils"), "-S", "-W", so]).stdout
    assert ".dynsym" in sections
    assert ".debug_info" not in sections and ".symtab" not in sections


def test_fmi3_aarch64_linux_needs_glibc_2_17_exports_fmi3_only_and_has_no_debug_info():
    for system in SYSTEMS:
        so = binary(system, ARM_LINUX, 3)
        header = run([tool("llvm-readelf", "llvm"), "-h", so]).stdout
        assert "AArch64" in header, header
        versions = glibc_versions(so, arm=True)
        assert versions and max(versions) <= (2, 17), versions
        assert elf_exports(so, arm=True) == fmi_function_names(3)
        sections = run([tool("llvm-readelf", "llvm"), "-S", "-W", so]).stdout
        assert ".dynsym" in sections
        assert ".debug_info" not in sections and ".symtab" not in sections


def dynamic_symbols(path: Path, arm: bool = False) -> str:
    """`objdump -T`: binutils' for x86-64 (all it reads here), LLVM's for ARM64."""
    objdump = tool("llvm-objdump", "llvm") if arm else tool("objdump", "binutils")
    out = run([objdump, "-T", path])
    assert out.returncode == 0, out.stderr
    return out.stdout


def elf_exports(path: Path, arm: bool = False) -> list[str]:
    out = dynamic_symbols(path, arm)
    names = []
    for line in out.splitlines():
        parts = line.split()
        # "addr flags ... section size [version] name"; undefined ones are in *UND*.
        if len(parts) >= 4 and re.fullmatch(r"[0-9a-f]{16}", parts[0]) and "*UND*" not in line:
            if " g " in line or " w " in line:
                names.append(parts[-1])
    return sorted(names)


def pe_exports(path: Path) -> list[str]:
    out = run([tool("x86_64-w64-mingw32-objdump", "binutils-mingw-w64-x86-64"), "-p", path]).stdout
    table = out.split("[Ordinal/Name Pointer] Table", 1)
    assert len(table) == 2, "no export name table"
    names = []
    for line in table[1].splitlines()[1:]:
        m = re.match(r"\s+\[\s*\d+\]\s+(\S+)$", line)
        if not m:
            break
        names.append(m.group(1))
    return sorted(names)


def macho_exports(path: Path, arch: str) -> list[str]:
    """The `arch` slice's (or thin library's) external symbols (llvm-nm), which must equal its
    exports trie, the table the dynamic loader reads (llvm-objdump --exports-trie)."""
    out = run([tool("llvm-nm", "llvm"), "--extern-only", "--defined-only", "--just-symbol-name",
               f"--arch={arch}", path])
    assert out.returncode == 0, out.stderr
    names = sorted(n[1:] if n.startswith("_") else n for n in out.stdout.split())
    trie = run([tool("llvm-objdump", "llvm"), "--macho", "--exports-trie", f"--arch={arch}", path])
    assert trie.returncode == 0, trie.stderr
    exported = sorted(ln.split()[1].removeprefix("_") for ln in trie.stdout.splitlines()
                      if re.match(r"0x[0-9A-Fa-f]+\s+\S+$", ln.strip()))
    assert exported == names, (arch, sorted(set(exported) ^ set(names))[:20])
    return names


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_each_binary_exports_exactly_its_versions_functions(system, fmi):
    want = fmi_function_names(fmi)
    assert elf_exports(binary(system, LINUX[fmi], fmi)) == want
    assert pe_exports(binary(system, WINDOWS[fmi], fmi)) == want
    for folder, arch in DARWIN[fmi]:
        assert macho_exports(binary(system, folder, fmi), arch) == want, arch


def macho_load_commands(dylib: Path, arch: str) -> list[tuple[str, str]]:
    """(command, name) of each load command that names a library, read by llvm-objdump."""
    out = run([tool("llvm-objdump", "llvm"), "--macho", "--private-headers", f"--arch={arch}",
               dylib])
    assert out.returncode == 0, out.stderr
    found, cmd = [], None
    for line in out.stdout.splitlines():
        words = line.split()
        if len(words) == 2 and words[0] == "cmd":
            cmd = words[1]
        elif len(words) >= 2 and words[0] == "name" and cmd and "DYLIB" in cmd:
            found.append((cmd, words[1]))
    return found


def lipo_info(dylib: Path) -> str:
    lipo = tool("llvm-lipo", "llvm") if shutil.which("llvm-lipo") else tool("llvm-lipo-14", "llvm-14")
    return run([lipo, "-info", dylib]).stdout


@pytest.mark.parametrize("system", SYSTEMS)
def test_darwin64_is_universal(system):
    info = lipo_info(binary(system, "darwin64"))
    assert "Architectures in the fat file" in info, info
    assert sorted(info.rsplit(":", 1)[1].split()) == ["arm64", "x86_64"], info


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_darwin_folders_hold_one_architecture_each(system):
    for folder, arch in DARWIN[3]:
        info = lipo_info(binary(system, folder, 3))
        assert "Non-fat file" in info and info.split()[-1] == arch, (folder, info)


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_darwin_binaries_link_only_libsystem(system, fmi):
    for folder, arch in DARWIN[fmi]:
        cmds = macho_load_commands(binary(system, folder, fmi), arch)
        # Its own install name, without the build machine's folders, and libSystem: no other
        # library loaded, weakly loaded or re-exported.
        assert cmds == [("LC_ID_DYLIB", "@rpath/libmotion_stage.dylib"),
                        ("LC_LOAD_DYLIB", "/usr/lib/libSystem.B.dylib")], (arch, cmds)


def macho_slices(data: bytes) -> dict[str, bytes]:
    """The slices of a universal Mach-O (fat header, big-endian), by architecture name."""
    import struct
    magic, n = struct.unpack_from(">II", data, 0)
    assert magic == 0xCAFEBABE, hex(magic)
    names = {0x01000007: "x86_64", 0x0100000C: "arm64"}
    slices = {}
    for i in range(n):
        cputype, _, offset, size, _ = struct.unpack_from(">iiIII", data, 8 + 20 * i)
        slices[names.get(cputype & 0xFFFFFFFF, hex(cputype))] = data[offset:offset + size]
    return slices


def code_signature_errors(macho: bytes) -> list[str]:
    """Checks the slice's code signature as macOS does before it maps the pages: every page hash
    of the code directory against the page's SHA-256. Empty when the signature is valid."""
    import hashlib
    import struct
    # mach_header_64: magic, cputype, cpusubtype, filetype, ncmds, ...
    magic, _, _, _, ncmds = struct.unpack_from("<IiiII", macho, 0)
    assert magic == 0xFEEDFACF, hex(magic)
    off, sig = 32, None
    for _ in range(ncmds):
        cmd, size = struct.unpack_from("<II", macho, off)
        if cmd == 0x1D:  # LC_CODE_SIGNATURE
            sig = struct.unpack_from("<II", macho, off + 8)
        off += size
    if sig is None:
        return ["no LC_CODE_SIGNATURE"]
    base = sig[0]
    sb_magic, _, count = struct.unpack_from(">III", macho, base)
    assert sb_magic == 0xFADE0CC0, hex(sb_magic)
    errors, seen = [], False
    for i in range(count):
        slot, blob = struct.unpack_from(">II", macho, base + 12 + 8 * i)
        cd = base + blob
        if slot != 0 or struct.unpack_from(">I", macho, cd)[0] != 0xFADE0C02:
            continue
        seen = True
        (_, _, _, _, hash_off, _, _, n_code, code_limit, hash_size, hash_type, _,
         page_log2) = struct.unpack_from(">IIIIIIIIIBBBB", macho, cd)
        if hash_type != 2 or hash_size != 32:
            return [f"hash type {hash_type} size {hash_size}, expected SHA-256"]
        if code_limit != base:
            errors.append(f"code limit {code_limit}, signature at {base}")
        page = 1 << page_log2
        if n_code != -(-code_limit // page):
            errors.append(f"{n_code} page hashes for {code_limit} bytes")
        for k in range(n_code):
            want = macho[cd + hash_off + 32 * k: cd + hash_off + 32 * (k + 1)]
            got = hashlib.sha256(macho[k * page: min((k + 1) * page, code_limit)]).digest()
            if want != got:
                errors.append(f"page {k} hash differs")
    return errors if seen else ["no code directory"]


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_darwin_arm64_code_carries_a_valid_code_signature(system, fmi):
    # Apple silicon loads only signed code: the linker signs the arm64 slice (ad hoc) and the
    # strip after it must keep every page hash right.
    if fmi == 2:
        slices = macho_slices(binary(system, "darwin64").read_bytes())
        assert sorted(slices) == ["arm64", "x86_64"]
    else:
        slices = {"arm64": binary(system, "aarch64-darwin", 3).read_bytes()}
    assert code_signature_errors(slices["arm64"]) == []
    # The check itself: one flipped byte in the code is one wrong page hash.
    broken = bytearray(slices["arm64"])
    broken[100] ^= 0xFF
    assert code_signature_errors(bytes(broken)) == ["page 0 hash differs"]


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_multi_platform_fmu_passes_fmpy_and_fmutool_checks(system, fmi):
    from fmpy.validation import validate_fmu
    path = fmu_file(system, fmi)
    with zipfile.ZipFile(path) as z:
        assert {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")} == set(FOLDERS[fmi])
    assert validate_fmu(str(path)) == []
    fmutool = Path(sys.executable).parent / "fmutool"
    r = run([fmutool, "-input", path, "-check"], timeout=120)
    assert r.returncode == 0 and "ERROR" not in r.stdout + r.stderr, r.stdout + r.stderr


# ---------------------------------------------------------------------------------------------
# fmu-build's own checks and failures.


def fmu_build(*args, env=None):
    if not FMU_BUILD.is_file():
        pytest.fail(f"{FMU_BUILD} is missing: run `cargo build --release -p fmu-build`")
    return run([FMU_BUILD, *args], env={**os.environ, **(env or {})}, cwd=REPO)


def stub_library(tmp: Path, compiler: str, extra: str | None, out: str) -> Path:
    """A C library exporting the 44 fmi2 names (and `extra`)."""
    names = fmi_function_names(2) + ([extra] if extra else [])
    src = tmp / "stub.c"
    decl = "__declspec(dllexport) " if "mingw" in compiler else ""
    src.write_text("".join(f"{decl}int {n}(void) {{ return 0; }}\n" for n in names))
    lib = tmp / out
    r = run([compiler, "-shared", "-fPIC", "-O1", "-s", "-o", lib, src])
    assert r.returncode == 0, r.stderr
    return lib


@pytest.mark.parametrize("platform,compiler,ext", [
    ("linux64", "gcc", "so"), ("win64", MINGW_GCC, "dll")])
def test_fmu_build_check_rejects_an_extra_export(tmp_path, platform, compiler, ext):
    tool(compiler, "gcc" if compiler == "gcc" else "gcc-mingw-w64-x86-64")
    good = stub_library(tmp_path, compiler, None, f"good.{ext}")
    r = fmu_build("--check-binary", platform, good)
    assert r.returncode == 0, r.stderr
    bad = stub_library(tmp_path, compiler, "extra_function", f"bad.{ext}")
    r = fmu_build("--check-binary", platform, bad)
    assert r.returncode != 0 and "extra_function" in r.stderr, r.stderr
    # Right exports, wrong format for the platform.
    r = fmu_build("--check-binary", "darwin64", good)
    assert r.returncode != 0 and "universal" in r.stderr, r.stderr


def test_all_platforms_without_cross_tools_names_the_packages(tmp_path):
    out = tmp_path / "fmu"
    r = fmu_build("--all-platforms", "--out-dir", out, env={
        "FMU_BUILD_MINGW_GCC": "/nonexistent/x86_64-w64-mingw32-gcc",
        "FMU_BUILD_LIPO": "/nonexistent/llvm-lipo",
        "FMU_BUILD_LD64_LLD": "/nonexistent/ld64.lld-16",
        "FMU_BUILD_TOOLS": str(tmp_path / "no-tools"),
    })
    assert r.returncode != 0
    for package in ("gcc-mingw-w64-x86-64", "apt package llvm", "apt package lld-16",
                    "cargo-zigbuild", "ziglang"):
        assert package in r.stderr, (package, r.stderr)
    assert "scripts/platforms.sh" in r.stderr
    assert not out.exists() or not any(out.iterdir())


def test_a_failed_platform_build_leaves_no_fmu(tmp_path):
    # Every cargo build is fresh from the test command's --all-platforms run; joining the macOS
    # slices fails. Nothing may be written, not even a partial archive.
    out = tmp_path / "fmu"
    r = fmu_build("--all-platforms", "--out-dir", out, env={"FMU_BUILD_LIPO": "/bin/false"})
    assert r.returncode != 0
    assert "-create failed" in r.stderr, r.stderr
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())


# ---------------------------------------------------------------------------------------------
# win64 under Wine against linux64, with the same C master.

LIMIT_CYCLE = {"k_p": 6.5e5, "k_i": 1e6, "k_d": 20.0}
OUTPUTS = {"alpha": ["q_t", "v_t", "z", "e_int", "e", "F_friction", "F_control"],
           "beta": ["q_t", "q_b", "v_t", "v_b", "z", "e_int", "e", "F_friction", "F_FI",
                    "F_control"]}
N_STATES = {"alpha": 4, "beta": 6}
H_CS, N_CS = 1e-3, 2000          # the default experiment: 2 s at 1 kHz
H_ME, N_ME = 2e-6, 20000         # explicit Euler well inside its stability limit, 40 ms
SAVE_AT = 1000


class Masters:
    """The C master (tests/platform/master.c) for each FMI version, built for Linux with gcc
    and for Windows with mingw, run under Wine; the FMI 3.0 one also for ARM64 Linux, run
    under qemu-user."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        tool("gcc", "gcc")
        tool(MINGW_GCC, "gcc-mingw-w64-x86-64")
        if not Path(WINE).is_file():
            pytest.fail(f"{WINE} is missing: install the Debian package wine64 "
                        "(bash scripts/platforms.sh --with-wine does)")
        self.exe = {}
        for fmi in (2, 3):
            flags = ["-O2", "-std=c99", "-Wall", "-Werror"] + (["-DFMI3"] if fmi == 3 else [])
            linux, windows = tmp / f"master{fmi}", tmp / f"master{fmi}.exe"
            r = run(["gcc", *flags, "-o", linux, MASTER_SRC / "master.c", "-ldl"])
            assert r.returncode == 0, r.stderr
            # C99 printf (17 significant digits printed exactly as on Linux).
            r = run([MINGW_GCC, *flags, "-D__USE_MINGW_ANSI_STDIO=1", "-o", windows,
                     MASTER_SRC / "master.c"])
            assert r.returncode == 0, r.stderr
            self.exe[fmi, "linux"], self.exe[fmi, "windows"] = linux, windows
        # The FMI 3.0 master for ARM64 Linux, by the zig that links the ARM64 library.
        if not ZIG_PYTHON.is_file():
            pytest.fail(f"{ZIG_PYTHON} is missing: run `bash scripts/platforms.sh`")
        arm = tmp / "master3-arm"
        r = run([ZIG_PYTHON, "-m", "ziglang", "cc", "-target", "aarch64-linux-gnu.2.17", "-O2",
                 "-std=c99", "-Wall", "-Werror", "-DFMI3", "-o", arm, MASTER_SRC / "master.c",
                 "-ldl"])
        assert r.returncode == 0, r.stderr
        self.exe[3, "arm"] = arm
        self.qemu = tool(QEMU, "qemu-user")
        if not (ARM_SYSROOT / "lib" / "ld-linux-aarch64.so.1").is_file():
            pytest.fail(f"{ARM_SYSROOT} has no ARM64 glibc: install the Debian package "
                        "libc6-arm64-cross (bash scripts/platforms.sh --with-wine does)")
        # Test-only stand-in for bcryptprimitives.dll, which Wine 8 lacks; the masters run in tmp.
        r = run([MINGW_GCC, "-O2", "-shared", "-o", tmp / "bcryptprimitives.dll",
                 MASTER_SRC / "bcryptprimitives.c", MASTER_SRC / "bcryptprimitives.def",
                 "-ladvapi32"])
        assert r.returncode == 0, r.stderr
        self.env = {**os.environ, "WINEPREFIX": str(tmp / "wineprefix"), "WINEDEBUG": "-all",
                    "WINEDLLOVERRIDES": "mscoree,mshtml=", "DISPLAY": ""}
        self.env.pop("WAYLAND_DISPLAY", None)

    @staticmethod
    def win_path(p: Path) -> str:
        return "Z:" + str(p).replace("/", "\\")

    def run(self, system, fmi, os_name, mode, h, n, params, *extra):
        # FMI 3.0 keeps FMI 2.0's value references (test_fmi3.py checks it).
        vs = variables(system)
        sets = ",".join(f"{vs[k].valueReference}={v!r}" for k, v in params.items()) or "-"
        outs = ",".join(str(vs[k].valueReference) for k in OUTPUTS[system])
        folder = {"linux": LINUX[fmi], "windows": WINDOWS[fmi], "arm": ARM_LINUX}[os_name]
        lib = binary(system, folder, fmi)
        args = [lib, fmu_token(system, fmi), mode, repr(h), str(n), sets, outs, *extra]
        env = {**self.env, "MASTER_NX": str(N_STATES[system])}
        if os_name == "windows":
            args = [self.win_path(a) if isinstance(a, Path) else a for a in args]
            cmd = [WINE, self.exe[fmi, os_name], *args]
        elif os_name == "arm":
            cmd = [self.qemu, "-L", ARM_SYSROOT, self.exe[fmi, os_name], *args]
        else:
            cmd = [self.exe[fmi, os_name], *args]
        # The master loads the DLL with LOAD_WITH_ALTERED_SEARCH_PATH: its imports are looked up
        # in the DLL's folder, the system folders, then the current folder (not the exe's), so
        # the stand-in bcryptprimitives.dll is found through the current folder.
        r = run(cmd, env=env, timeout=900, cwd=self.tmp)
        assert r.returncode == 0, (folder, r.returncode, r.stderr[-2000:])
        rows = np.array([[float(x) for x in ln.split()] for ln in r.stdout.splitlines()])
        assert rows.shape[1] == 1 + len(OUTPUTS[system]), rows.shape
        return rows


def fmu_token(system: str, fmi: int) -> str:
    """The GUID (FMI 2.0) or instantiation token (FMI 3.0) of the FMU."""
    with zipfile.ZipFile(fmu_file(system, fmi)) as z:
        xml = z.read("modelDescription.xml").decode()
    attr = "guid" if fmi == 2 else "instantiationToken"
    return re.search(rf'{attr}="([^"]+)"', xml).group(1)


@pytest.fixture(scope="module")
def masters():
    tmp = Path(tempfile.mkdtemp(prefix="motion-stage-wine-"))
    yield Masters(tmp)
    shutil.rmtree(tmp, ignore_errors=True)


def assert_same_signals(win, lin, what):
    assert win.shape == lin.shape, (what, win.shape, lin.shape)
    np.testing.assert_array_equal(win[:, 0], lin[:, 0])
    for j in range(1, lin.shape[1]):
        span = np.ptp(lin[:, j])
        # The criterion: 1e-9 of each signal's range (floor for a constant signal).
        tol = 1e-9 * span if span > 0 else 1e-300
        err = np.max(np.abs(win[:, j] - lin[:, j]))
        assert err <= tol, f"{what}: column {j}: max |win - linux| = {err:.3e}, range {span:.3e}"


@VERSIONS
@pytest.mark.parametrize("scenario", ["default", "limit_cycle"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_win64_under_wine_matches_linux64_in_co_simulation(masters, system, scenario, fmi):
    params = LIMIT_CYCLE if scenario == "limit_cycle" else {}
    lin = masters.run(system, fmi, "linux", "cs", H_CS, N_CS, params)
    win = masters.run(system, fmi, "windows", "cs", H_CS, N_CS, params)
    # The run moved: q_t follows the 10 mm/s ramp to about 2 cm.
    assert 0.015 < lin[-1, 1] < 0.025, lin[-1]
    assert_same_signals(win, lin, f"{system} {scenario} CS FMI {fmi}")


@pytest.mark.parametrize("scenario", ["default", "limit_cycle"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_co_simulation_under_wine_is_fmi2s(masters, system, scenario):
    # One core under both interfaces: the same numbers, on Windows as on Linux.
    params = LIMIT_CYCLE if scenario == "limit_cycle" else {}
    v2 = masters.run(system, 2, "windows", "cs", H_CS, N_CS, params)
    v3 = masters.run(system, 3, "windows", "cs", H_CS, N_CS, params)
    np.testing.assert_array_equal(v3, v2)


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_win64_under_wine_matches_linux64_in_model_exchange_euler(masters, system, fmi):
    lin = masters.run(system, fmi, "linux", "me", H_ME, N_ME, {})
    win = masters.run(system, fmi, "windows", "me", H_ME, N_ME, {})
    assert np.all(np.isfinite(lin)) and np.ptp(lin[:, 1]) > 0
    assert_same_signals(win, lin, f"{system} ME Euler FMI {fmi}")


@VERSIONS
@pytest.mark.parametrize("system", SYSTEMS)
def test_state_serialized_on_linux64_continues_on_win64(masters, system, fmi, tmp_path):
    state = tmp_path / "state.bin"
    full = masters.run(system, fmi, "linux", "cs", H_CS, N_CS, LIMIT_CYCLE, "--save",
                       str(SAVE_AT), state)
    assert state.stat().st_size > 0
    resumed = masters.run(system, fmi, "windows", "cs", H_CS, N_CS, {}, "--load", str(SAVE_AT),
                          state)
    # The gains come with the state: the resumed run is the limit-cycle one, not the default.
    assert_same_signals(resumed, full[SAVE_AT:], f"{system} resumed on Windows, FMI {fmi}")


@pytest.mark.parametrize("scenario", ["default", "limit_cycle"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_aarch64_linux_under_qemu_matches_x86_64_linux(masters, system, scenario):
    params = LIMIT_CYCLE if scenario == "limit_cycle" else {}
    x86 = masters.run(system, 3, "linux", "cs", H_CS, N_CS, params)
    arm = masters.run(system, 3, "arm", "cs", H_CS, N_CS, params)
    assert 0.015 < x86[-1, 1] < 0.025, x86[-1]
    assert_same_signals(arm, x86, f"{system} {scenario} CS on ARM64")


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_state_serialized_on_x86_64_continues_on_aarch64(masters, system, tmp_path):
    state = tmp_path / "state.bin"
    full = masters.run(system, 3, "linux", "cs", H_CS, N_CS, LIMIT_CYCLE, "--save",
                       str(SAVE_AT), state)
    resumed = masters.run(system, 3, "arm", "cs", H_CS, N_CS, {}, "--load", str(SAVE_AT), state)
    assert_same_signals(resumed, full[SAVE_AT:], f"{system} resumed on ARM64")
