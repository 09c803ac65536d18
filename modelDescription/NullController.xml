<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="NullController" guid="{f0f4463d-b8c2-22f6-548b-6fa17f17f584}" description="Benchmark floor: the controller&apos;s 8 inputs and 2 outputs, and no computation" author="adaptive-jacobian-fmu" version="0.1.0" copyright="Copyright (c) 2026 The adaptive-jacobian-fmu developers" license="MIT OR Apache-2.0 (at your option); texts in documentation/licenses/" generationTool="adaptive-jacobian-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="NullController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Refused calls and errors (fmi2Error)"/>
    <Category name="logStatusFatal" description="Internal failures (fmi2Fatal)"/>
    <Category name="logStatusDiscard" description="Discarded steps (fmi2Discard)"/>
    <Category name="logStatusWarning" description="Warnings (fmi2Warning), e.g. a nearly singular estimated Jacobian"/>
    <Category name="logEvents" description="Life-cycle events: initialization, reset, termination, FMU state"/>
    <Category name="logCalls" description="Every call of an FMI function (verbose)"/>
    <Category name="logStepSize" description="Warnings (fmi2Warning) of the step-size check: the communication step exceeds the estimated stability bound of the sampled loop"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.0001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="theta[1]" valueReference="0" description="Joint angles (ignored)" causality="input" variability="continuous"><Real unit="rad" start="0.0"/></ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="theta[2]" valueReference="1" description="Joint angles (ignored)" causality="input" variability="continuous"><Real unit="rad" start="0.0"/></ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="theta_dot[1]" valueReference="2" description="Joint rates (ignored)" causality="input" variability="continuous"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="theta_dot[2]" valueReference="3" description="Joint rates (ignored)" causality="input" variability="continuous"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="x[1]" valueReference="4" description="End-effector position (ignored)" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="x[2]" valueReference="5" description="End-effector position (ignored)" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="x_dot[1]" valueReference="6" description="End-effector velocity (ignored)" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="x_dot[2]" valueReference="7" description="End-effector velocity (ignored)" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="u[1]" valueReference="8" description="Always 0" causality="output" variability="continuous" initial="calculated"><Real unit="A"/></ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="u[2]" valueReference="9" description="Always 0" causality="output" variability="continuous" initial="calculated"><Real unit="A"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
