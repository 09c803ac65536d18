<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PlanarArmPlant" instantiationToken="{0968ddee-96fd-70b2-05ec-87c632de68c5}" description="2-DOF planar arm in a horizontal plane with DC motors, M(theta) theta_ddot + C theta_dot = KT u (Zhou et al., Complexity 2020, 5070354, (1)-(3)), KT piecewise constant in time or an input" author="adaptive-jacobian-fmu" version="0.1.0" copyright="Copyright (c) 2026 The adaptive-jacobian-fmu developers" license="MIT OR Apache-2.0 (at your option); texts in documentation/licenses/" generationTool="adaptive-jacobian-fmu 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="PlanarArmPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="N.m/A"><BaseUnit kg="1" m="2" s="-2" A="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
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
    <Float64 name="u" valueReference="1" description="Motor currents u, held over each communication step" causality="input" variability="continuous" unit="A" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="KT" valueReference="2" description="Actuator gain KT (used when kt_source = input)" causality="input" variability="continuous" unit="N.m/A" start="1.2 1.0"><Dimension start="2"/></Float64>
    <Float64 name="theta" valueReference="3" description="Joint angles theta" causality="output" variability="continuous" initial="calculated" unit="rad"><Dimension start="2"/></Float64>
    <Float64 name="theta_dot" valueReference="4" description="Joint rates theta_dot" causality="output" variability="continuous" initial="calculated" unit="rad/s"><Dimension start="2"/></Float64>
    <Float64 name="x" valueReference="5" description="End-effector position x = f(theta), (40), true kinematics" causality="output" variability="continuous" initial="calculated" unit="m"><Dimension start="2"/></Float64>
    <Float64 name="x_dot" valueReference="6" description="End-effector velocity x_dot = J(theta) theta_dot, true kinematics" causality="output" variability="continuous" initial="calculated" unit="m/s"><Dimension start="2"/></Float64>
    <Float64 name="tau" valueReference="7" description="Joint torque KT u over the last step" causality="output" variability="continuous" initial="calculated" unit="N.m"><Dimension start="2"/></Float64>
    <Float64 name="phi_d" valueReference="8" description="Dynamic parameters [a1, a2, a3, a4] of M and C" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" start="0.6278 0.2875 0.1162 0.2013"><Dimension start="4"/></Float64>
    <Float64 name="l1" valueReference="9" description="Length of link 1" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.31"/>
    <Float64 name="l2" valueReference="10" description="Length of link 2" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.35"/>
    <Float64 name="lo" valueReference="11" description="Tool offset length" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.1"/>
    <Float64 name="theta_o" valueReference="12" description="Tool offset angle; phi_k = [l1, l2 + lo cos theta_o, lo sin theta_o]" causality="parameter" variability="fixed" initial="exact" unit="rad" start="0.7853981633974483"/>
    <Float64 name="theta0" valueReference="13" description="Initial joint angles" causality="parameter" variability="fixed" initial="exact" unit="rad" start="1.5707963267948966 0.5235987755982989"><Dimension start="2"/></Float64>
    <Float64 name="theta_dot0" valueReference="14" description="Initial joint rates" causality="parameter" variability="fixed" initial="exact" unit="rad/s" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="KT0" valueReference="15" description="Actuator gain for t &lt; t_KT1 (kt_source = schedule)" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" start="1.2 1.0"><Dimension start="2"/></Float64>
    <Float64 name="KT1" valueReference="16" description="Actuator gain for t_KT1 &lt;= t &lt; t_KT2" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" start="1.2 1.0"><Dimension start="2"/></Float64>
    <Float64 name="KT2" valueReference="17" description="Actuator gain for t &gt;= t_KT2" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" start="1.2 1.0"><Dimension start="2"/></Float64>
    <Float64 name="t_KT1" valueReference="18" description="First switching time of the KT schedule" causality="parameter" variability="fixed" initial="exact" unit="s" start="5.0"/>
    <Float64 name="t_KT2" valueReference="19" description="Second switching time of the KT schedule; &gt;= t_KT1" causality="parameter" variability="fixed" initial="exact" unit="s" start="13.0"/>
    <Float64 name="max_substep" valueReference="20" description="Largest RK4 sub-step inside a communication step; &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="s" start="2.5e-5"/>
    <Float64 name="max_joint_rate" valueReference="21" description="A joint rate beyond this counts as divergence: the step is discarded" causality="parameter" variability="fixed" initial="exact" unit="rad/s" start="10000.0"/>
    <Int32 name="kt_source" valueReference="22" description="Where KT comes from: the schedule parameters or the KT input (1 = schedule, 2 = input)" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies="1 2"/>
    <InitialUnknown valueReference="3" dependencies="8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <InitialUnknown valueReference="4" dependencies="8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <InitialUnknown valueReference="5" dependencies="8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <InitialUnknown valueReference="6" dependencies="8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <InitialUnknown valueReference="7" dependencies="1 2 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
  </ModelStructure>
</fmiModelDescription>
