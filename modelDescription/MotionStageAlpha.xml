<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="MotionStageAlpha" guid="{d7ee9931-1ace-880b-bd91-b5b3b97106c2}" description="Precision motion stage with LuGre friction, PID + feedforward (System alpha: conventional stage, one body)" author="The motion-stage authors" version="0.1.0" copyright="Copyright (c) 2026 The motion-stage authors; MIT license" license="MIT" generationTool="motion-stage fmu-build 0.1.0" generationDateAndTime="2026-12-15T00:00:00Z" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="MotionStageAlpha" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="MotionStageAlpha" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="N/(m.s)">
      <BaseUnit kg="1" s="-3"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000"/>
      <DisplayUnit name="um" factor="1000000"/>
    </Unit>
    <Unit name="m.s">
      <BaseUnit m="1" s="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="mm/s" factor="1000"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ReferenceSource" description="where the reference trajectory comes from">
      <Enumeration>
        <Item name="internal_ramp" value="1" description="r = v_r t"/>
        <Item name="external" value="2" description="r, r_dot, r_ddot from the inputs"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="SolverMethod" description="internal integrator used in Co-Simulation">
      <Enumeration>
        <Item name="auto" value="1" description="explicit, switching to implicit while the problem is stiff"/>
        <Item name="dopri5" value="2" description="Dormand-Prince 5(4), adaptive, explicit"/>
        <Item name="rodas5p" value="3" description="Rodas5P, L-stable Rosenbrock method of order 5 using the analytic Jacobian"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="errors: invalid calls, values, failed steps"/>
    <Category name="logStatusWarning" description="warnings, e.g. no slipping equilibrium for the stability analysis"/>
    <Category name="logCalls" description="every FMI function call; only when named in fmi2SetDebugLogging"/>
    <Category name="logEvents" description="initialization, parameter retuning and state restoration"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="m_t" valueReference="1" description="table mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="m_b" valueReference="2" description="bearing mass (alpha moves m_t + m_b as one body)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="f_S" valueReference="3" description="static friction force (f_S &gt;= f_C)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="6.5"/>
    </ScalarVariable>
    <ScalarVariable name="f_C" valueReference="4" description="Coulomb friction force" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="5.1"/>
    </ScalarVariable>
    <ScalarVariable name="v_s" valueReference="5" description="Stribeck velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" min="0" start="0.0167"/>
    </ScalarVariable>
    <ScalarVariable name="sigma_0" valueReference="6" description="bristle stiffness" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="0" start="2200000"/>
    </ScalarVariable>
    <ScalarVariable name="sigma_1" valueReference="7" description="bristle micro-damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" start="237"/>
    </ScalarVariable>
    <ScalarVariable name="sigma_2" valueReference="8" description="viscous friction coefficient" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" start="14.2"/>
    </ScalarVariable>
    <ScalarVariable name="k_p" valueReference="11" description="proportional gain" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/m" min="0" start="20000"/>
    </ScalarVariable>
    <ScalarVariable name="k_i" valueReference="12" description="integral gain" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/(m.s)" min="0" start="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="k_d" valueReference="13" description="derivative gain" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.s/m" min="0" start="200"/>
    </ScalarVariable>
    <ScalarVariable name="v_r" valueReference="14" description="velocity of the internal ramp reference; operating point of the linear analysis" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="mm/s" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="reference_source" valueReference="15" description="internal_ramp: r = v_r t; external: inputs r, r_dot, r_ddot" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ReferenceSource" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="reference_source_int" valueReference="25" description="reference_source as an Integer, for importers without enumerations (the same value; a non-default value set through either form wins over the default set through the other): 1 = internal_ramp, 2 = external" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="use_internal_controller" valueReference="16" description="false: plant only, F_ext is the whole actuator force" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="use_feedforward" valueReference="17" description="adds the feedforward force (m_t + m_b) r_ddot" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="solver" valueReference="18" description="internal integrator (Co-Simulation)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="SolverMethod" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="solver_int" valueReference="26" description="solver as an Integer, for importers without enumerations (the same value; a non-default value set through either form wins over the default set through the other): 1 = auto, 2 = dopri5, 3 = rodas5p" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="3" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="rel_tol" valueReference="19" description="relative tolerance of the internal integrator (Co-Simulation); absolute tolerance = rel_tol * nominal" causality="parameter" variability="fixed" initial="exact">
      <Real min="1e-12" max="0.1" start="1e-6"/>
    </ScalarVariable>
    <ScalarVariable name="max_step" valueReference="20" description="largest internal step of the integrator (Co-Simulation); 0: no limit" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="21" description="external reference position" causality="input" variability="continuous">
      <Real unit="m" displayUnit="mm" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="r_dot" valueReference="22" description="external reference velocity" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="mm/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="r_ddot" valueReference="23" description="external reference acceleration" causality="input" variability="continuous">
      <Real unit="m/s2" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_ext" valueReference="24" description="external force on the table" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q_t" valueReference="31" description="table position" causality="output" variability="continuous" initial="exact">
      <Real unit="m" displayUnit="mm" nominal="0.001" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v_t" valueReference="32" description="table velocity" causality="output" variability="continuous" initial="exact">
      <Real unit="m/s" displayUnit="mm/s" nominal="0.01" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="z" valueReference="35" description="LuGre bristle deflection" causality="output" variability="continuous" initial="exact">
      <Real unit="m" displayUnit="um" nominal="2.318181818181818e-6" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="e_int" valueReference="36" description="integral of the tracking error q_t - r" causality="output" variability="continuous" initial="exact">
      <Real unit="m.s" nominal="0.001" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(q_t)" valueReference="41" description="derivative of q_t" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="25"/>
    </ScalarVariable>
    <ScalarVariable name="der(v_t)" valueReference="42" description="derivative of v_t" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="26"/>
    </ScalarVariable>
    <ScalarVariable name="der(z)" valueReference="45" description="derivative of z" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="27"/>
    </ScalarVariable>
    <ScalarVariable name="der(e_int)" valueReference="46" description="derivative of e_int" causality="local" variability="continuous" initial="calculated">
      <Real unit="m" derivative="28"/>
    </ScalarVariable>
    <ScalarVariable name="r_ref" valueReference="51" description="reference in use" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="52" description="tracking error q_t - r" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="um"/>
    </ScalarVariable>
    <ScalarVariable name="e_dot" valueReference="53" description="velocity error v_t - r_dot" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="mm/s"/>
    </ScalarVariable>
    <ScalarVariable name="F_friction" valueReference="55" description="LuGre friction force on the sliding body" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_control" valueReference="57" description="force of the internal controller (PID + feedforward)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_max" valueReference="61" description="largest real part of the eigenvalues at the slipping equilibrium (v_r, current gains); NaN when v_r = 0 (no slipping equilibrium)" causality="calculatedParameter" variability="tunable" initial="calculated">
      <Real unit="1/s"/>
    </ScalarVariable>
    <ScalarVariable name="linearly_stable" valueReference="62" description="lambda_max &lt; 0" causality="calculatedParameter" variability="tunable" initial="calculated">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="25" dependencies="25"/>
      <Unknown index="26" dependencies="26"/>
      <Unknown index="27" dependencies="27"/>
      <Unknown index="28" dependencies="28"/>
      <Unknown index="33" dependencies="21"/>
      <Unknown index="34" dependencies="21 25"/>
      <Unknown index="35" dependencies="22 26"/>
      <Unknown index="36" dependencies="26 27"/>
      <Unknown index="37" dependencies="21 22 23 25 26 28"/>
    </Outputs>
    <Derivatives>
      <Unknown index="29" dependencies="26"/>
      <Unknown index="30" dependencies="21 22 23 24 25 26 27 28"/>
      <Unknown index="31" dependencies="26 27"/>
      <Unknown index="32" dependencies="21 25"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
