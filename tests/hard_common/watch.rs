//! A watchdog for tests that must not hang: the worker announces each call, a thread on the
//! side ends the process with a message when one runs longer than the limit, so that a hang
//! fails the test instead of stopping CI.

#![allow(dead_code)]

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub struct Watch {
    t0: Instant,
    started_ns: AtomicU64,
    busy: AtomicBool,
    what: Mutex<String>,
    /// The slowest call so far: seconds and description.
    pub slowest: Mutex<(f64, String)>,
}

impl Watch {
    /// Starts the watchdog thread; it lives as long as the process.
    pub fn start(limit_s: f64) -> Arc<Watch> {
        let w = Arc::new(Watch {
            t0: Instant::now(),
            started_ns: AtomicU64::new(0),
            busy: AtomicBool::new(false),
            what: Mutex::new(String::new()),
            slowest: Mutex::new((0.0, String::new())),
        });
        let dog = w.clone();
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_millis(50));
            if dog.busy.load(Ordering::SeqCst) {
                let started = dog.started_ns.load(Ordering::SeqCst) as f64 * 1e-9;
                let running = dog.t0.elapsed().as_secs_f64() - started;
                if running > limit_s && dog.busy.load(Ordering::SeqCst) {
                    eprintln!(
                        "WATCHDOG: a call did not return within {limit_s} s: {}",
                        dog.what.lock().unwrap()
                    );
                    std::process::exit(101);
                }
            }
        });
        w
    }

    /// Runs `f` as one watched call described by `what`.
    pub fn call<T>(&self, what: impl FnOnce() -> String, f: impl FnOnce() -> T) -> T {
        *self.what.lock().unwrap() = what();
        self.started_ns
            .store(self.t0.elapsed().as_nanos() as u64, Ordering::SeqCst);
        self.busy.store(true, Ordering::SeqCst);
        let t = Instant::now();
        let r = f();
        let dt = t.elapsed().as_secs_f64();
        self.busy.store(false, Ordering::SeqCst);
        let mut s = self.slowest.lock().unwrap();
        if dt > s.0 {
            *s = (dt, self.what.lock().unwrap().clone());
        }
        r
    }
}
