<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="NullController" instantiationToken="{f0f4463d-b8c2-22f6-548b-6fa17f17f584}" description="Benchmark floor: the controller&apos;s 8 inputs and 2 outputs, and no computation" author="adaptive-jacobian-fmu" version="0.1.0" copyright="Copyright (c) 2026 The adaptive-jacobian-fmu developers" license="MIT OR Apache-2.0 (at your option); texts in documentation/licenses/" generationTool="adaptive-jacobian-fmu 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="NullController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Refused calls and errors (fmi3Error)"/>
    <Category name="logStatusFatal" description="Internal failures (fmi3Fatal)"/>
    <Category name="logStatusDiscard" description="Discarded steps (fmi3Discard)"/>
    <Category name="logStatusWarning" description="Warnings (fmi3Warning), e.g. a nearly singular estimated Jacobian"/>
    <Category name="logEvents" description="Life-cycle events: initialization, reset, termination, FMU state"/>
    <Category name="logCalls" description="Every call of an FMI function (verbose)"/>
    <Category name="logStepSize" description="Warnings (fmi3Warning) of the step-size check: the communication step exceeds the estimated stability bound of the sampled loop"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.0001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s" description="Simulation time"/>
    <Float64 name="theta" valueReference="1" description="Joint angles (ignored)" causality="input" variability="continuous" unit="rad" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="theta_dot" valueReference="2" description="Joint rates (ignored)" causality="input" variability="continuous" unit="rad/s" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="x" valueReference="3" description="End-effector position (ignored)" causality="input" variability="continuous" unit="m" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="x_dot" valueReference="4" description="End-effector velocity (ignored)" causality="input" variability="continuous" unit="m/s" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="u" valueReference="5" description="Always 0" causality="output" variability="continuous" initial="calculated" unit="A"><Dimension start="2"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="5" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
