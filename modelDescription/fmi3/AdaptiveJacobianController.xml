<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="AdaptiveJacobianController" instantiationToken="{d088a36b-40e2-7138-500e-ddfdb56e18fc}" description="Adaptive inverse-Jacobian tracking controller for a 2-DOF arm with uncertain kinematics, dynamics and actuator gains (Zhou et al., Complexity 2020, 5070354): laws (22), (41), (42) with adaptation (24)-(26)" author="adaptive-jacobian-fmu" version="0.1.0" copyright="Copyright (c) 2026 The adaptive-jacobian-fmu developers" license="MIT OR Apache-2.0 (at your option); texts in documentation/licenses/" generationTool="adaptive-jacobian-fmu 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="AdaptiveJacobianController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="1"/>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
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
    <Float64 name="theta" valueReference="1" description="Joint angles theta" causality="input" variability="continuous" unit="rad" start="1.5707963267948966 0.5235987755982989"><Dimension start="2"/></Float64>
    <Float64 name="theta_dot" valueReference="2" description="Joint rates theta_dot" causality="input" variability="continuous" unit="rad/s" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="x" valueReference="3" description="Measured end-effector position x (start: the forward kinematics of the start theta for the paper&apos;s arm)" causality="input" variability="continuous" unit="m" start="-0.27159258262890673 0.6389907958348058"><Dimension start="2"/></Float64>
    <Float64 name="x_dot" valueReference="4" description="Measured end-effector velocity x_dot (used when velocity_source = measured)" causality="input" variability="continuous" unit="m/s" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="xd" valueReference="5" description="Desired position xd (used when reference = external)" causality="input" variability="continuous" unit="m" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="xd_dot" valueReference="6" description="Desired velocity xd_dot (used when reference = external)" causality="input" variability="continuous" unit="m/s" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="xd_ddot" valueReference="7" description="Desired acceleration xd_ddot (used when reference = external)" causality="input" variability="continuous" unit="m/s2" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="u" valueReference="8" description="Motor currents u, (22) / (41) / (42), computed from the inputs sampled at the start of the step" causality="output" variability="continuous" initial="calculated" unit="A"><Dimension start="2"/></Float64>
    <Float64 name="e" valueReference="9" description="Tracking error e = x - xd, (6)" causality="output" variability="continuous" initial="calculated" unit="m"><Dimension start="2"/></Float64>
    <Float64 name="s" valueReference="10" description="Sliding vector s = theta_dot - theta_dot_r, (9)" causality="output" variability="continuous" initial="calculated" unit="rad/s"><Dimension start="2"/></Float64>
    <Float64 name="phi_k_hat" valueReference="11" description="Kinematic parameter estimate, (24)" causality="output" variability="continuous" initial="calculated" unit="m"><Dimension start="3"/></Float64>
    <Float64 name="phi_d_hat" valueReference="12" description="Dynamic parameter estimate, (25)" causality="output" variability="continuous" initial="calculated" unit="kg.m2"><Dimension start="4"/></Float64>
    <Float64 name="phi_a_hat" valueReference="13" description="Actuator parameter estimate, (26)" causality="output" variability="continuous" initial="calculated" unit="1"><Dimension start="2"/></Float64>
    <Float64 name="alpha" valueReference="14" description="Task-space error gain alpha of (7); alpha &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="3.2"/>
    <Float64 name="phi" valueReference="15" description="Weight phi of the velocity error in (24); phi &gt;= 0, alpha*phi &lt;= 1" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.11"/>
    <Float64 name="Kr" valueReference="16" description="Diagonal of the sliding gain Kr of (22), (23); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" start="3.5 3.5"><Dimension start="2"/></Float64>
    <Float64 name="K" valueReference="17" description="Diagonal of the nominal actuator gain K of (22); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" start="0.8 0.9"><Dimension start="2"/></Float64>
    <Float64 name="Kv" valueReference="18" description="Diagonal of the velocity gain Kv of law (41); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="3.5 3.5"><Dimension start="2"/></Float64>
    <Float64 name="Kp" valueReference="19" description="Diagonal of the position gain Kp of law (41) (alpha Kv by default); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="11.2 11.2"><Dimension start="2"/></Float64>
    <Float64 name="Gamma_k" valueReference="20" description="Diagonal of the kinematic adaptation gain of (24); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="1/rad" start="2.8 2.8 2.8"><Dimension start="3"/></Float64>
    <Float64 name="Gamma_d" valueReference="21" description="Diagonal of the dynamic adaptation gain of (25); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="kg.m2.s2/rad2" start="0.001 0.001 0.001 0.001"><Dimension start="4"/></Float64>
    <Float64 name="Gamma_a" valueReference="22" description="Diagonal of the actuator adaptation gain of (26); &gt;= 0 (0 switches it off)" causality="parameter" variability="fixed" initial="exact" unit="1/(N.m.rad)" start="0.001 0.001"><Dimension start="2"/></Float64>
    <Float64 name="phi_k_hat0" valueReference="23" description="Initial kinematic estimate" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.26 0.08 0.07"><Dimension start="3"/></Float64>
    <Float64 name="phi_d_hat0" valueReference="24" description="Initial dynamic estimate" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" start="0.0 0.0 0.0 0.0"><Dimension start="4"/></Float64>
    <Float64 name="phi_a_hat0" valueReference="25" description="Initial actuator estimate (the paper&apos;s; 1 - K/KT would be exact)" causality="parameter" variability="fixed" initial="exact" unit="1" start="-19.0 -16.0"><Dimension start="2"/></Float64>
    <Float64 name="circle_center" valueReference="26" description="Centre of the built-in desired circle" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.33 0.41"><Dimension start="2"/></Float64>
    <Float64 name="circle_radius" valueReference="27" description="Radius of the built-in desired circle; &gt;= 0" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.1"/>
    <Float64 name="circle_rate" valueReference="28" description="Angular rate of the built-in desired circle" causality="parameter" variability="fixed" initial="exact" unit="rad/s" start="3.0"/>
    <Float64 name="circle_phase" valueReference="29" description="Phase of the built-in desired circle at t = 0" causality="parameter" variability="fixed" initial="exact" unit="rad" start="0.54"/>
    <Float64 name="velocity_filter_time_constant" valueReference="30" description="Time constant of the filter that differentiates x (velocity_source = filtered_position); &gt; 0" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.002"/>
    <Float64 name="singularity_threshold" valueReference="31" description="Below this |det J_hat| the damped inverse is used (with a warning); &gt;= 0" causality="parameter" variability="fixed" initial="exact" unit="m2" start="1e-6"/>
    <Float64 name="u_max" valueReference="32" description="Current limit: |u_i| &lt;= u_max_i; while a channel is limited the adaptation (24)-(26) stops (anti-windup); &gt; 0, or 0 (the default) = no limit" causality="parameter" variability="fixed" initial="exact" unit="A" start="0.0 0.0"><Dimension start="2"/></Float64>
    <Float64 name="phi_k_min" valueReference="33" description="Lower corner of the box that the projection keeps phi_k_hat in; &lt; phi_k_max; phi_k_min = phi_k_max (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0 0.0 0.0"><Dimension start="3"/></Float64>
    <Float64 name="phi_k_max" valueReference="34" description="Upper corner of the box that the projection keeps phi_k_hat in; &gt; phi_k_min; phi_k_max = phi_k_min (the default: both 0) = no bound on that component" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0 0.0 0.0"><Dimension start="3"/></Float64>
    <Float64 name="blend_time" valueReference="35" description="Smooth start: the built-in circle is entered from x(t0) at rest by a quintic blend over this time; &gt;= 0, 0 = off" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.0"/>
    <Float64 name="step_check_KT" valueReference="36" description="Motor gain KT the step-size check assumes (not used by the law): at exit-init the largest expected (init check); tunable, the online check uses its current value, so a master that knows KT(t) may set it; finite, &gt; 0" causality="parameter" variability="tunable" initial="exact" unit="N.m/A" start="1.2 1.0"><Dimension start="2"/></Float64>
    <Float64 name="step_check_phi_d" valueReference="37" description="Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" start="0.6278 0.2875 0.1162 0.2013"><Dimension start="4"/></Float64>
    <Float64 name="step_bound" valueReference="38" description="Step-size check: the largest stable communication step estimated from the initial estimates (step_check = initial) or at the last sample from the current estimates and state (step_check = online); INF: no fast mode; see docs/design.md" causality="local" variability="continuous" initial="calculated" unit="s"/>
    <Float64 name="step_check_phi_k" valueReference="39" description="Nominal kinematic parameters the online step-size check assumes for d(x_dot)/d(theta_dot) = J(theta) (not used by the law); finite" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.31 0.42071067811865476 0.07071067811865475"><Dimension start="3"/></Float64>
    <Float64 name="det_J_hat_min" valueReference="40" description="Floor of |det J_hat| kept by the projection of the kinematic adaptation (24): while |det J_hat| &lt;= det_J_hat_min, the part of d(phi_k_hat)/dt that would decrease |det J_hat| is projected out (Ioannou &amp; Sun 1996, ch. 4 gradient projection); &gt;= 0, 0 (the default) = off" causality="parameter" variability="fixed" initial="exact" unit="m2" start="0.0"/>
    <Float64 name="kinematic_normalisation" valueReference="41" description="Normalisation c of the kinematic adaptation (24): d(phi_k_hat)/dt = Gamma_k Yk^T (phi dx_dot + dx) / (1 + c |Yk|^2), |Yk| the Frobenius norm of the kinematic regressor Yk(theta, theta_dot_r) (Ioannou &amp; Sun 1996, ch. 4 normalised gradient); &gt;= 0, 0 (the default) = off" causality="parameter" variability="fixed" initial="exact" unit="s2/rad2" start="0.0"/>
    <Int32 name="law" valueReference="42" description="Control law: proposed (22), transpose_jacobian (41), no_actuator_adaptation (42) (1 = proposed, 2 = transpose_jacobian, 3 = no_actuator_adaptation)" causality="parameter" variability="fixed" initial="exact" min="1" max="3" start="1"/>
    <Int32 name="reference" valueReference="43" description="Desired trajectory: built-in circle or the xd inputs (1 = internal_circle, 2 = external)" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Int32 name="velocity_source" valueReference="44" description="Task velocity: the x_dot input, or x differentiated by a filter (1 = measured, 2 = filtered_position)" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Int32 name="step_check" valueReference="45" description="Step-size check: at exit-init and on a change of h (initial), or also at every step from the current state (online, output step_bound) (1 = initial, 2 = online)" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="8" dependencies="1 2 3 4 5 6 7"/>
    <Output valueReference="9" dependencies="1 2 3 4 5 6 7"/>
    <Output valueReference="10" dependencies="1 2 3 4 5 6 7"/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <InitialUnknown valueReference="8" dependencies="1 2 3 4 5 6 7 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 39 40 41 42 43 44 45"/>
    <InitialUnknown valueReference="9" dependencies="1 2 3 4 5 6 7 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 39 40 41 42 43 44 45"/>
    <InitialUnknown valueReference="10" dependencies="1 2 3 4 5 6 7 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 39 40 41 42 43 44 45"/>
    <InitialUnknown valueReference="11" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 39 40 41 42 43 44 45"/>
    <InitialUnknown valueReference="12" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 39 40 41 42 43 44 45"/>
    <InitialUnknown valueReference="13" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 39 40 41 42 43 44 45"/>
  </ModelStructure>
</fmiModelDescription>
