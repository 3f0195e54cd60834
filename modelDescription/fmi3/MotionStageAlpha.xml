<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="MotionStageAlpha" instantiationToken="{d4b0ff64-b0f7-83e9-a72b-0c670a1ecd71}" description="Precision motion stage with LuGre friction, PID + feedforward (System alpha: conventional stage, one body)" author="The motion-stage authors" version="0.1.0" copyright="Copyright (c) 2026 The motion-stage authors; MIT license" license="MIT" generationTool="motion-stage fmu-build 0.1.0" generationDateAndTime="2026-12-15T00:00:00Z" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="MotionStageAlpha" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="MotionStageAlpha" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="1" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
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
    <EnumerationType name="ReferenceSource" description="where the reference trajectory comes from">
      <Item name="internal_ramp" value="1" description="r = v_r t"/>
      <Item name="external" value="2" description="r, r_dot, r_ddot from the inputs"/>
    </EnumerationType>
    <EnumerationType name="SolverMethod" description="internal integrator used in Co-Simulation">
      <Item name="auto" value="1" description="explicit, switching to implicit while the problem is stiff"/>
      <Item name="dopri5" value="2" description="Dormand-Prince 5(4), adaptive, explicit"/>
      <Item name="rodas5p" value="3" description="Rodas5P, L-stable Rosenbrock method of order 5 using the analytic Jacobian"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="errors: invalid calls, values, failed steps"/>
    <Category name="logStatusWarning" description="warnings, e.g. no slipping equilibrium for the stability analysis"/>
    <Category name="logCalls" description="every FMI function call; only when named in fmi3SetDebugLogging"/>
    <Category name="logEvents" description="initialization, parameter retuning and state restoration"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="m_t" valueReference="1" description="table mass" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="1"/>
    <Float64 name="m_b" valueReference="2" description="bearing mass (alpha moves m_t + m_b as one body)" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="0.5"/>
    <Float64 name="f_S" valueReference="3" description="static friction force (f_S &gt;= f_C)" causality="parameter" variability="fixed" initial="exact" unit="N" min="0" start="6.5"/>
    <Float64 name="f_C" valueReference="4" description="Coulomb friction force" causality="parameter" variability="fixed" initial="exact" unit="N" min="0" start="5.1"/>
    <Float64 name="v_s" valueReference="5" description="Stribeck velocity" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0" start="0.0167"/>
    <Float64 name="sigma_0" valueReference="6" description="bristle stiffness" causality="parameter" variability="fixed" initial="exact" unit="N/m" min="0" start="2200000"/>
    <Float64 name="sigma_1" valueReference="7" description="bristle micro-damping" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0" start="237"/>
    <Float64 name="sigma_2" valueReference="8" description="viscous friction coefficient" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0" start="14.2"/>
    <Float64 name="k_p" valueReference="11" description="proportional gain" causality="parameter" variability="tunable" initial="exact" unit="N/m" min="0" start="20000"/>
    <Float64 name="k_i" valueReference="12" description="integral gain" causality="parameter" variability="tunable" initial="exact" unit="N/(m.s)" min="0" start="1000000"/>
    <Float64 name="k_d" valueReference="13" description="derivative gain" causality="parameter" variability="tunable" initial="exact" unit="N.s/m" min="0" start="200"/>
    <Float64 name="v_r" valueReference="14" description="velocity of the internal ramp reference; operating point of the linear analysis" causality="parameter" variability="fixed" initial="exact" unit="m/s" displayUnit="mm/s" start="0.01"/>
    <Enumeration name="reference_source" valueReference="15" description="internal_ramp: r = v_r t; external: inputs r, r_dot, r_ddot" causality="parameter" variability="fixed" initial="exact" declaredType="ReferenceSource" start="1"/>
    <Int32 name="reference_source_int" valueReference="25" description="reference_source as an Integer, for importers without enumerations (the same value; a non-default value set through either form wins over the default set through the other): 1 = internal_ramp, 2 = external" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Boolean name="use_internal_controller" valueReference="16" description="false: plant only, F_ext is the whole actuator force" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Boolean name="use_feedforward" valueReference="17" description="adds the feedforward force (m_t + m_b) r_ddot" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Enumeration name="solver" valueReference="18" description="internal integrator (Co-Simulation)" causality="parameter" variability="fixed" initial="exact" declaredType="SolverMethod" start="1"/>
    <Int32 name="solver_int" valueReference="26" description="solver as an Integer, for importers without enumerations (the same value; a non-default value set through either form wins over the default set through the other): 1 = auto, 2 = dopri5, 3 = rodas5p" causality="parameter" variability="fixed" initial="exact" min="1" max="3" start="1"/>
    <Float64 name="rel_tol" valueReference="19" description="relative tolerance of the internal integrator (Co-Simulation); absolute tolerance = rel_tol * nominal" causality="parameter" variability="fixed" initial="exact" min="1e-12" max="0.1" start="1e-6"/>
    <Float64 name="max_step" valueReference="20" description="largest internal step of the integrator (Co-Simulation); 0: no limit" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" start="0"/>
    <Float64 name="r" valueReference="21" description="external reference position" causality="input" variability="continuous" unit="m" displayUnit="mm" start="0"/>
    <Float64 name="r_dot" valueReference="22" description="external reference velocity" causality="input" variability="continuous" unit="m/s" displayUnit="mm/s" start="0"/>
    <Float64 name="r_ddot" valueReference="23" description="external reference acceleration" causality="input" variability="continuous" unit="m/s2" start="0"/>
    <Float64 name="F_ext" valueReference="24" description="external force on the table" causality="input" variability="continuous" unit="N" start="0"/>
    <Float64 name="q_t" valueReference="31" description="table position" causality="output" variability="continuous" initial="exact" unit="m" displayUnit="mm" nominal="0.001" start="0"/>
    <Float64 name="v_t" valueReference="32" description="table velocity" causality="output" variability="continuous" initial="exact" unit="m/s" displayUnit="mm/s" nominal="0.01" start="0"/>
    <Float64 name="z" valueReference="35" description="LuGre bristle deflection" causality="output" variability="continuous" initial="exact" unit="m" displayUnit="um" nominal="2.318181818181818e-6" start="0"/>
    <Float64 name="e_int" valueReference="36" description="integral of the tracking error q_t - r" causality="output" variability="continuous" initial="exact" unit="m.s" nominal="0.001" start="0"/>
    <Float64 name="der(q_t)" valueReference="41" description="derivative of q_t" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="31"/>
    <Float64 name="der(v_t)" valueReference="42" description="derivative of v_t" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="32"/>
    <Float64 name="der(z)" valueReference="45" description="derivative of z" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="35"/>
    <Float64 name="der(e_int)" valueReference="46" description="derivative of e_int" causality="local" variability="continuous" initial="calculated" unit="m" derivative="36"/>
    <Float64 name="r_ref" valueReference="51" description="reference in use" causality="output" variability="continuous" initial="calculated" unit="m" displayUnit="mm"/>
    <Float64 name="e" valueReference="52" description="tracking error q_t - r" causality="output" variability="continuous" initial="calculated" unit="m" displayUnit="um"/>
    <Float64 name="e_dot" valueReference="53" description="velocity error v_t - r_dot" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="mm/s"/>
    <Float64 name="F_friction" valueReference="55" description="LuGre friction force on the sliding body" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="F_control" valueReference="57" description="force of the internal controller (PID + feedforward)" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="lambda_max" valueReference="61" description="largest real part of the eigenvalues at the slipping equilibrium (v_r, current gains); NaN when v_r = 0 (no slipping equilibrium)" causality="calculatedParameter" variability="tunable" initial="calculated" unit="1/s"/>
    <Boolean name="linearly_stable" valueReference="62" description="lambda_max &lt; 0" causality="calculatedParameter" variability="tunable" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="31" dependencies="31"/>
    <Output valueReference="32" dependencies="32"/>
    <Output valueReference="35" dependencies="35"/>
    <Output valueReference="36" dependencies="36"/>
    <Output valueReference="51" dependencies="21"/>
    <Output valueReference="52" dependencies="21 31"/>
    <Output valueReference="53" dependencies="22 32"/>
    <Output valueReference="55" dependencies="32 35"/>
    <Output valueReference="57" dependencies="21 22 23 31 32 36"/>
    <ContinuousStateDerivative valueReference="41" dependencies="32"/>
    <ContinuousStateDerivative valueReference="42" dependencies="21 22 23 24 31 32 35 36"/>
    <ContinuousStateDerivative valueReference="45" dependencies="32 35"/>
    <ContinuousStateDerivative valueReference="46" dependencies="21 31"/>
    <InitialUnknown valueReference="41"/>
    <InitialUnknown valueReference="42"/>
    <InitialUnknown valueReference="45"/>
    <InitialUnknown valueReference="46"/>
    <InitialUnknown valueReference="51"/>
    <InitialUnknown valueReference="52"/>
    <InitialUnknown valueReference="53"/>
    <InitialUnknown valueReference="55"/>
    <InitialUnknown valueReference="57"/>
    <InitialUnknown valueReference="61"/>
    <InitialUnknown valueReference="62"/>
  </ModelStructure>
</fmiModelDescription>
