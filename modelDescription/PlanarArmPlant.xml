<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PlanarArmPlant" guid="{0968ddee-96fd-70b2-05ec-87c632de68c5}" description="2-DOF planar arm in a horizontal plane with DC motors, M(theta) theta_ddot + C theta_dot = KT u (Zhou et al., Complexity 2020, 5070354, (1)-(3)), KT piecewise constant in time or an input" author="adaptive-jacobian-fmu" version="0.1.0" copyright="Copyright (c) 2026 The adaptive-jacobian-fmu developers" license="MIT OR Apache-2.0 (at your option); texts in documentation/licenses/" generationTool="adaptive-jacobian-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PlanarArmPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="N.m/A"><BaseUnit kg="1" m="2" s="-2" A="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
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
    <ScalarVariable name="u[1]" valueReference="0" description="Motor currents u, held over each communication step" causality="input" variability="continuous"><Real unit="A" start="0.0"/></ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="u[2]" valueReference="1" description="Motor currents u, held over each communication step" causality="input" variability="continuous"><Real unit="A" start="0.0"/></ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="KT[1]" valueReference="2" description="Actuator gain KT (used when kt_source = input)" causality="input" variability="continuous"><Real unit="N.m/A" start="1.2"/></ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="KT[2]" valueReference="3" description="Actuator gain KT (used when kt_source = input)" causality="input" variability="continuous"><Real unit="N.m/A" start="1.0"/></ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="theta[1]" valueReference="4" description="Joint angles theta" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="theta[2]" valueReference="5" description="Joint angles theta" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="theta_dot[1]" valueReference="6" description="Joint rates theta_dot" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="theta_dot[2]" valueReference="7" description="Joint rates theta_dot" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="x[1]" valueReference="8" description="End-effector position x = f(theta), (40), true kinematics" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="x[2]" valueReference="9" description="End-effector position x = f(theta), (40), true kinematics" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="x_dot[1]" valueReference="10" description="End-effector velocity x_dot = J(theta) theta_dot, true kinematics" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="x_dot[2]" valueReference="11" description="End-effector velocity x_dot = J(theta) theta_dot, true kinematics" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="tau[1]" valueReference="12" description="Joint torque KT u over the last step" causality="output" variability="continuous" initial="calculated"><Real unit="N.m"/></ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="tau[2]" valueReference="13" description="Joint torque KT u over the last step" causality="output" variability="continuous" initial="calculated"><Real unit="N.m"/></ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="phi_d[1]" valueReference="14" description="Dynamic parameters [a1, a2, a3, a4] of M and C" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.6278"/></ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="phi_d[2]" valueReference="15" description="Dynamic parameters [a1, a2, a3, a4] of M and C" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.2875"/></ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="phi_d[3]" valueReference="16" description="Dynamic parameters [a1, a2, a3, a4] of M and C" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.1162"/></ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="phi_d[4]" valueReference="17" description="Dynamic parameters [a1, a2, a3, a4] of M and C" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.2013"/></ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="l1" valueReference="18" description="Length of link 1" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.31"/></ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="l2" valueReference="19" description="Length of link 2" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.35"/></ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="lo" valueReference="20" description="Tool offset length" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.1"/></ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="theta_o" valueReference="21" description="Tool offset angle; phi_k = [l1, l2 + lo cos theta_o, lo sin theta_o]" causality="parameter" variability="fixed" initial="exact"><Real unit="rad" start="0.7853981633974483"/></ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="theta0[1]" valueReference="22" description="Initial joint angles" causality="parameter" variability="fixed" initial="exact"><Real unit="rad" start="1.5707963267948966"/></ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="theta0[2]" valueReference="23" description="Initial joint angles" causality="parameter" variability="fixed" initial="exact"><Real unit="rad" start="0.5235987755982989"/></ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="theta_dot0[1]" valueReference="24" description="Initial joint rates" causality="parameter" variability="fixed" initial="exact"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="theta_dot0[2]" valueReference="25" description="Initial joint rates" causality="parameter" variability="fixed" initial="exact"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="KT0[1]" valueReference="26" description="Actuator gain for t &lt; t_KT1 (kt_source = schedule)" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="1.2"/></ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="KT0[2]" valueReference="27" description="Actuator gain for t &lt; t_KT1 (kt_source = schedule)" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="1.0"/></ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="KT1[1]" valueReference="28" description="Actuator gain for t_KT1 &lt;= t &lt; t_KT2" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="1.2"/></ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="KT1[2]" valueReference="29" description="Actuator gain for t_KT1 &lt;= t &lt; t_KT2" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="1.0"/></ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="KT2[1]" valueReference="30" description="Actuator gain for t &gt;= t_KT2" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="1.2"/></ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="KT2[2]" valueReference="31" description="Actuator gain for t &gt;= t_KT2" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="1.0"/></ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="t_KT1" valueReference="32" description="First switching time of the KT schedule" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="5.0"/></ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="t_KT2" valueReference="33" description="Second switching time of the KT schedule; &gt;= t_KT1" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="13.0"/></ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="max_substep" valueReference="34" description="Largest RK4 sub-step inside a communication step; &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="2.5e-5"/></ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="max_joint_rate" valueReference="35" description="A joint rate beyond this counts as divergence: the step is discarded" causality="parameter" variability="fixed" initial="exact"><Real unit="rad/s" start="10000.0"/></ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="kt_source" valueReference="0" description="Where KT comes from: the schedule parameters or the KT input (1 = schedule, 2 = input)" causality="parameter" variability="fixed" initial="exact"><Integer start="1" min="1" max="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="1 2 3 4"/>
      <Unknown index="14" dependencies="1 2 3 4"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="6" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="7" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="8" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="9" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="10" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="11" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="12" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="13" dependencies="1 2 3 4 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
      <Unknown index="14" dependencies="1 2 3 4 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
