<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AdaptiveJacobianController" guid="{d088a36b-40e2-7138-500e-ddfdb56e18fc}" description="Adaptive inverse-Jacobian tracking controller for a 2-DOF arm with uncertain kinematics, dynamics and actuator gains (Zhou et al., Complexity 2020, 5070354): laws (22), (41), (42) with adaptation (24)-(26)" author="adaptive-jacobian-fmu" version="0.1.0" copyright="Copyright (c) 2026 The adaptive-jacobian-fmu developers" license="MIT OR Apache-2.0 (at your option); texts in documentation/licenses/" generationTool="adaptive-jacobian-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="AdaptiveJacobianController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="1"/>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="N.m/A"><BaseUnit kg="1" m="2" s="-2" A="-1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="1/rad"><BaseUnit rad="-1"/></Unit>
    <Unit name="kg.m2.s2/rad2"><BaseUnit kg="1" m="2" s="2" rad="-2"/></Unit>
    <Unit name="1/(N.m.rad)"><BaseUnit kg="-1" m="-2" s="2" rad="-1"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="s2/rad2"><BaseUnit s="2" rad="-2"/></Unit>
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
    <ScalarVariable name="theta[1]" valueReference="0" description="Joint angles theta" causality="input" variability="continuous"><Real unit="rad" start="1.5707963267948966"/></ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="theta[2]" valueReference="1" description="Joint angles theta" causality="input" variability="continuous"><Real unit="rad" start="0.5235987755982989"/></ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="theta_dot[1]" valueReference="2" description="Joint rates theta_dot" causality="input" variability="continuous"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="theta_dot[2]" valueReference="3" description="Joint rates theta_dot" causality="input" variability="continuous"><Real unit="rad/s" start="0.0"/></ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="x[1]" valueReference="4" description="Measured end-effector position x (start: the forward kinematics of the start theta for the paper&apos;s arm)" causality="input" variability="continuous"><Real unit="m" start="-0.27159258262890673"/></ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="x[2]" valueReference="5" description="Measured end-effector position x (start: the forward kinematics of the start theta for the paper&apos;s arm)" causality="input" variability="continuous"><Real unit="m" start="0.6389907958348058"/></ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="x_dot[1]" valueReference="6" description="Measured end-effector velocity x_dot (used when velocity_source = measured)" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="x_dot[2]" valueReference="7" description="Measured end-effector velocity x_dot (used when velocity_source = measured)" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="xd[1]" valueReference="8" description="Desired position xd (used when reference = external)" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="xd[2]" valueReference="9" description="Desired position xd (used when reference = external)" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="xd_dot[1]" valueReference="10" description="Desired velocity xd_dot (used when reference = external)" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="xd_dot[2]" valueReference="11" description="Desired velocity xd_dot (used when reference = external)" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="xd_ddot[1]" valueReference="12" description="Desired acceleration xd_ddot (used when reference = external)" causality="input" variability="continuous"><Real unit="m/s2" start="0.0"/></ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="xd_ddot[2]" valueReference="13" description="Desired acceleration xd_ddot (used when reference = external)" causality="input" variability="continuous"><Real unit="m/s2" start="0.0"/></ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="u[1]" valueReference="14" description="Motor currents u, (22) / (41) / (42), computed from the inputs sampled at the start of the step" causality="output" variability="continuous" initial="calculated"><Real unit="A"/></ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="u[2]" valueReference="15" description="Motor currents u, (22) / (41) / (42), computed from the inputs sampled at the start of the step" causality="output" variability="continuous" initial="calculated"><Real unit="A"/></ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="e[1]" valueReference="16" description="Tracking error e = x - xd, (6)" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="e[2]" valueReference="17" description="Tracking error e = x - xd, (6)" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="s[1]" valueReference="18" description="Sliding vector s = theta_dot - theta_dot_r, (9)" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="s[2]" valueReference="19" description="Sliding vector s = theta_dot - theta_dot_r, (9)" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="phi_k_hat[1]" valueReference="20" description="Kinematic parameter estimate, (24)" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="phi_k_hat[2]" valueReference="21" description="Kinematic parameter estimate, (24)" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="phi_k_hat[3]" valueReference="22" description="Kinematic parameter estimate, (24)" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="phi_d_hat[1]" valueReference="23" description="Dynamic parameter estimate, (25)" causality="output" variability="continuous" initial="calculated"><Real unit="kg.m2"/></ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="phi_d_hat[2]" valueReference="24" description="Dynamic parameter estimate, (25)" causality="output" variability="continuous" initial="calculated"><Real unit="kg.m2"/></ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="phi_d_hat[3]" valueReference="25" description="Dynamic parameter estimate, (25)" causality="output" variability="continuous" initial="calculated"><Real unit="kg.m2"/></ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="phi_d_hat[4]" valueReference="26" description="Dynamic parameter estimate, (25)" causality="output" variability="continuous" initial="calculated"><Real unit="kg.m2"/></ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="phi_a_hat[1]" valueReference="27" description="Actuator parameter estimate, (26)" causality="output" variability="continuous" initial="calculated"><Real unit="1"/></ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="phi_a_hat[2]" valueReference="28" description="Actuator parameter estimate, (26)" causality="output" variability="continuous" initial="calculated"><Real unit="1"/></ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="alpha" valueReference="29" description="Task-space error gain alpha of (7); alpha &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="1/s" start="3.2"/></ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="phi" valueReference="30" description="Weight phi of the velocity error in (24); phi &gt;= 0, alpha*phi &lt;= 1" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="0.11"/></ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="Kr[1]" valueReference="31" description="Diagonal of the sliding gain Kr of (22), (23); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m.s/rad" start="3.5"/></ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="Kr[2]" valueReference="32" description="Diagonal of the sliding gain Kr of (22), (23); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m.s/rad" start="3.5"/></ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="K[1]" valueReference="33" description="Diagonal of the nominal actuator gain K of (22); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="0.8"/></ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="K[2]" valueReference="34" description="Diagonal of the nominal actuator gain K of (22); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N.m/A" start="0.9"/></ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="Kv[1]" valueReference="35" description="Diagonal of the velocity gain Kv of law (41); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N.s/m" start="3.5"/></ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="Kv[2]" valueReference="36" description="Diagonal of the velocity gain Kv of law (41); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N.s/m" start="3.5"/></ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="Kp[1]" valueReference="37" description="Diagonal of the position gain Kp of law (41) (alpha Kv by default); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N/m" start="11.2"/></ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="Kp[2]" valueReference="38" description="Diagonal of the position gain Kp of law (41) (alpha Kv by default); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="N/m" start="11.2"/></ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="Gamma_k[1]" valueReference="39" description="Diagonal of the kinematic adaptation gain of (24); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="1/rad" start="2.8"/></ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="Gamma_k[2]" valueReference="40" description="Diagonal of the kinematic adaptation gain of (24); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="1/rad" start="2.8"/></ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="Gamma_k[3]" valueReference="41" description="Diagonal of the kinematic adaptation gain of (24); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="1/rad" start="2.8"/></ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="Gamma_d[1]" valueReference="42" description="Diagonal of the dynamic adaptation gain of (25); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2.s2/rad2" start="0.001"/></ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="Gamma_d[2]" valueReference="43" description="Diagonal of the dynamic adaptation gain of (25); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2.s2/rad2" start="0.001"/></ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="Gamma_d[3]" valueReference="44" description="Diagonal of the dynamic adaptation gain of (25); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2.s2/rad2" start="0.001"/></ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="Gamma_d[4]" valueReference="45" description="Diagonal of the dynamic adaptation gain of (25); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2.s2/rad2" start="0.001"/></ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="Gamma_a[1]" valueReference="46" description="Diagonal of the actuator adaptation gain of (26); &gt;= 0 (0 switches it off)" causality="parameter" variability="fixed" initial="exact"><Real unit="1/(N.m.rad)" start="0.001"/></ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="Gamma_a[2]" valueReference="47" description="Diagonal of the actuator adaptation gain of (26); &gt;= 0 (0 switches it off)" causality="parameter" variability="fixed" initial="exact"><Real unit="1/(N.m.rad)" start="0.001"/></ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="phi_k_hat0[1]" valueReference="48" description="Initial kinematic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.26"/></ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="phi_k_hat0[2]" valueReference="49" description="Initial kinematic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.08"/></ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="phi_k_hat0[3]" valueReference="50" description="Initial kinematic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.07"/></ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="phi_d_hat0[1]" valueReference="51" description="Initial dynamic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.0"/></ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="phi_d_hat0[2]" valueReference="52" description="Initial dynamic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.0"/></ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="phi_d_hat0[3]" valueReference="53" description="Initial dynamic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.0"/></ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="phi_d_hat0[4]" valueReference="54" description="Initial dynamic estimate" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.0"/></ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="phi_a_hat0[1]" valueReference="55" description="Initial actuator estimate (the paper&apos;s; 1 - K/KT would be exact)" causality="parameter" variability="fixed" initial="exact"><Real unit="1" start="-19.0"/></ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="phi_a_hat0[2]" valueReference="56" description="Initial actuator estimate (the paper&apos;s; 1 - K/KT would be exact)" causality="parameter" variability="fixed" initial="exact"><Real unit="1" start="-16.0"/></ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="circle_center[1]" valueReference="57" description="Centre of the built-in desired circle" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.33"/></ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="circle_center[2]" valueReference="58" description="Centre of the built-in desired circle" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.41"/></ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="circle_radius" valueReference="59" description="Radius of the built-in desired circle; &gt;= 0" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.1"/></ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="circle_rate" valueReference="60" description="Angular rate of the built-in desired circle" causality="parameter" variability="fixed" initial="exact"><Real unit="rad/s" start="3.0"/></ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="circle_phase" valueReference="61" description="Phase of the built-in desired circle at t = 0" causality="parameter" variability="fixed" initial="exact"><Real unit="rad" start="0.54"/></ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="velocity_filter_time_constant" valueReference="62" description="Time constant of the filter that differentiates x (velocity_source = filtered_position); &gt; 0" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="0.002"/></ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="singularity_threshold" valueReference="63" description="Below this |det J_hat| the damped inverse is used (with a warning); &gt;= 0" causality="parameter" variability="fixed" initial="exact"><Real unit="m2" start="1e-6"/></ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="u_max[1]" valueReference="64" description="Current limit: |u_i| &lt;= u_max_i; while a channel is limited the adaptation (24)-(26) stops (anti-windup); &gt; 0, or 0 (the default) = no limit" causality="parameter" variability="fixed" initial="exact"><Real unit="A" start="0.0"/></ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="u_max[2]" valueReference="65" description="Current limit: |u_i| &lt;= u_max_i; while a channel is limited the adaptation (24)-(26) stops (anti-windup); &gt; 0, or 0 (the default) = no limit" causality="parameter" variability="fixed" initial="exact"><Real unit="A" start="0.0"/></ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="phi_k_min[1]" valueReference="66" description="Lower corner of the box that the projection keeps phi_k_hat in; &lt; phi_k_max; phi_k_min = phi_k_max (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="phi_k_min[2]" valueReference="67" description="Lower corner of the box that the projection keeps phi_k_hat in; &lt; phi_k_max; phi_k_min = phi_k_max (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="phi_k_min[3]" valueReference="68" description="Lower corner of the box that the projection keeps phi_k_hat in; &lt; phi_k_max; phi_k_min = phi_k_max (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="phi_k_max[1]" valueReference="69" description="Upper corner of the box that the projection keeps phi_k_hat in; &gt; phi_k_min; phi_k_max = phi_k_min (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="phi_k_max[2]" valueReference="70" description="Upper corner of the box that the projection keeps phi_k_hat in; &gt; phi_k_min; phi_k_max = phi_k_min (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="phi_k_max[3]" valueReference="71" description="Upper corner of the box that the projection keeps phi_k_hat in; &gt; phi_k_min; phi_k_max = phi_k_min (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="blend_time" valueReference="72" description="Smooth start: the built-in circle is entered from x(t0) at rest by a quintic blend over this time; &gt;= 0, 0 = off" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="0.0"/></ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="step_check_KT[1]" valueReference="73" description="Motor gain KT the step-size check assumes (not used by the law): at exit-init the largest expected (init check); tunable, the online check uses its current value, so a master that knows KT(t) may set it; finite, &gt; 0" causality="parameter" variability="tunable" initial="exact"><Real unit="N.m/A" start="1.2"/></ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="step_check_KT[2]" valueReference="74" description="Motor gain KT the step-size check assumes (not used by the law): at exit-init the largest expected (init check); tunable, the online check uses its current value, so a master that knows KT(t) may set it; finite, &gt; 0" causality="parameter" variability="tunable" initial="exact"><Real unit="N.m/A" start="1.0"/></ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="step_check_phi_d[1]" valueReference="75" description="Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.6278"/></ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="step_check_phi_d[2]" valueReference="76" description="Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.2875"/></ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="step_check_phi_d[3]" valueReference="77" description="Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.1162"/></ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="step_check_phi_d[4]" valueReference="78" description="Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite" causality="parameter" variability="fixed" initial="exact"><Real unit="kg.m2" start="0.2013"/></ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="step_bound" valueReference="79" description="Step-size check: the largest stable communication step estimated from the initial estimates (step_check = initial) or at the last sample from the current estimates and state (step_check = online); INF: no fast mode; see docs/design.md" causality="local" variability="continuous" initial="calculated"><Real unit="s"/></ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="step_check_phi_k[1]" valueReference="80" description="Nominal kinematic parameters the online step-size check assumes for d(x_dot)/d(theta_dot) = J(theta) (not used by the law); finite" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.31"/></ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="step_check_phi_k[2]" valueReference="81" description="Nominal kinematic parameters the online step-size check assumes for d(x_dot)/d(theta_dot) = J(theta) (not used by the law); finite" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.42071067811865476"/></ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="step_check_phi_k[3]" valueReference="82" description="Nominal kinematic parameters the online step-size check assumes for d(x_dot)/d(theta_dot) = J(theta) (not used by the law); finite" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0.07071067811865475"/></ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="det_J_hat_min" valueReference="83" description="Floor of |det J_hat| kept by the projection of the kinematic adaptation (24): while |det J_hat| &lt;= det_J_hat_min, the part of d(phi_k_hat)/dt that would decrease |det J_hat| is projected out (Ioannou &amp; Sun 1996, ch. 4 gradient projection); &gt;= 0, 0 (the default) = off" causality="parameter" variability="fixed" initial="exact"><Real unit="m2" start="0.0"/></ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="kinematic_normalisation" valueReference="84" description="Normalisation c of the kinematic adaptation (24): d(phi_k_hat)/dt = Gamma_k Yk^T (phi dx_dot + dx) / (1 + c |Yk|^2), |Yk| the Frobenius norm of the kinematic regressor Yk(theta, theta_dot_r) (Ioannou &amp; Sun 1996, ch. 4 normalised gradient); &gt;= 0, 0 (the default) = off" causality="parameter" variability="fixed" initial="exact"><Real unit="s2/rad2" start="0.0"/></ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="law" valueReference="0" description="Control law: proposed (22), transpose_jacobian (41), no_actuator_adaptation (42) (1 = proposed, 2 = transpose_jacobian, 3 = no_actuator_adaptation)" causality="parameter" variability="fixed" initial="exact"><Integer start="1" min="1" max="3"/></ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="reference" valueReference="1" description="Desired trajectory: built-in circle or the xd inputs (1 = internal_circle, 2 = external)" causality="parameter" variability="fixed" initial="exact"><Integer start="1" min="1" max="2"/></ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="velocity_source" valueReference="2" description="Task velocity: the x_dot input, or x differentiated by a filter (1 = measured, 2 = filtered_position)" causality="parameter" variability="fixed" initial="exact"><Integer start="1" min="1" max="2"/></ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="step_check" valueReference="3" description="Step-size check: at exit-init and on a change of h (initial), or also at every step from the current state (online, output step_bound) (1 = initial, 2 = online)" causality="parameter" variability="fixed" initial="exact"><Integer start="1" min="1" max="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14"/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="21" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="22" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="23" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="24" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="25" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="26" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="27" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="28" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
      <Unknown index="29" dependencies="30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 81 82 83 84 85 86 87 88 89"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
