<?xml version="1.0" encoding="UTF-8"?>
<!-- Rendered by freexo-fmu (fmu/src/vars.rs) from the variable table; do not edit by hand: run `cargo xtask fmu` or `cargo xtask render`. -->
<fmiModelDescription fmiVersion="2.0" modelName="freexo_plant" guid="{3bcf35b0-7d67-452f-958f-c606e845993a}" description="FREE exoskeleton with the wearer's arm: 7 joint position servos (PD + gravity compensation, torque and velocity limits, end stops) on the rigid-body dynamics of the chain, fixed-step integration inside each 1 ms step" generationTool="freexo-fmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="freexo_plant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialisation, resets, state save/restore, resource loading"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning (e.g. held output on invalid input)"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error (misuse, bad arguments, bad resources)"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal (internal panic caught at the FFI boundary)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="theta_cmd_1" valueReference="0" description="Commanded joint angle 1 (girdle elevation), rad (connect the controller's theta_1)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="theta_cmd_2" valueReference="1" description="Commanded joint angle 2 (girdle protraction), rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="theta_cmd_3" valueReference="2" description="Commanded joint angle 3 (GH joint 1, MDH), rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="theta_cmd_4" valueReference="3" description="Commanded joint angle 4 (GH joint 2, MDH), rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="theta_cmd_5" valueReference="4" description="Commanded joint angle 5 (GH joint 3, MDH), rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="theta_cmd_6" valueReference="5" description="Commanded joint angle 6 (elbow flexion, MDH), rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="theta_cmd_7" valueReference="6" description="Commanded joint angle 7 (forearm pronation/supination, MDH), rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="measured_theta_1" valueReference="7" description="Measured joint angle 1 (encoder: noise and quantisation applied), rad (connect to the controller's measured_theta_1)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="measured_theta_2" valueReference="8" description="Measured joint angle 2, rad" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="measured_theta_3" valueReference="9" description="Measured joint angle 3, rad" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="measured_theta_4" valueReference="10" description="Measured joint angle 4, rad" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="measured_theta_5" valueReference="11" description="Measured joint angle 5, rad" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="measured_theta_6" valueReference="12" description="Measured joint angle 6, rad" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="measured_theta_7" valueReference="13" description="Measured joint angle 7, rad" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="velocity_1" valueReference="14" description="Joint velocity 1 (true, no noise), rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="velocity_2" valueReference="15" description="Joint velocity 2, rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="velocity_3" valueReference="16" description="Joint velocity 3, rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="velocity_4" valueReference="17" description="Joint velocity 4, rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="velocity_5" valueReference="18" description="Joint velocity 5, rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="velocity_6" valueReference="19" description="Joint velocity 6, rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="velocity_7" valueReference="20" description="Joint velocity 7, rad/s" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="torque_1" valueReference="21" description="Joint torque 1 applied by the servo (after the torque limit), N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="torque_2" valueReference="22" description="Joint torque 2, N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="torque_3" valueReference="23" description="Joint torque 3, N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="torque_4" valueReference="24" description="Joint torque 4, N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="torque_5" valueReference="25" description="Joint torque 5, N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="torque_6" valueReference="26" description="Joint torque 6, N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="torque_7" valueReference="27" description="Joint torque 7, N.m" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="status" valueReference="28" description="Step outcome: 0 no step yet, 1 stepped on the command, 3 invalid (non-finite) command: the last valid command was held" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="theta0_1" valueReference="29" description="Initial joint angle 1 (the plant starts at rest), rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="theta0_2" valueReference="30" description="Initial joint angle 2, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="theta0_3" valueReference="31" description="Initial joint angle 3, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="theta0_4" valueReference="32" description="Initial joint angle 4, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="theta0_5" valueReference="33" description="Initial joint angle 5, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="theta0_6" valueReference="34" description="Initial joint angle 6, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="theta0_7" valueReference="35" description="Initial joint angle 7, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="height_m" valueReference="36" description="Subject height, m (scales the hand; the arm's lengths come from the kinematic model)" causality="parameter" variability="fixed">
      <Real unit="m" start="1.77"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="mass_kg" valueReference="37" description="Subject body mass, kg (scales every segment mass and inertia, de Leva 1996)" causality="parameter" variability="fixed">
      <Real unit="kg" start="73.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="bandwidth_hz" valueReference="38" description="-3 dB bandwidth of each joint's position servo (Kp, Kd from the joint's effective inertia), Hz" causality="parameter" variability="fixed">
      <Real unit="Hz" start="10.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="damping_ratio" valueReference="39" description="Damping ratio of each joint's position servo" causality="parameter" variability="fixed">
      <Real start="0.7"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="torque_limit_n_m" valueReference="40" description="Limit on |torque| of every joint, N.m (INF = none)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="40.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="velocity_limit_scale" valueReference="41" description="Joint velocity limits = this times the kinematic model's velocity limits" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="end_stop_stiffness_n_m_per_rad" valueReference="42" description="Stiffness of the end stops at the kinematic model's joint limits, N.m/rad" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="10000.0"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="substep_s" valueReference="43" description="Fixed integration step inside each 1 ms tick, s" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0001"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="noise_std_rad" valueReference="44" description="Standard deviation of the seeded Gaussian noise on the measured joint angles, rad (0 = none)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="quantisation_rad" valueReference="45" description="Encoder resolution of the measured joint angles, rad (0 = none)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="seed" valueReference="46" description="Seed of the measurement noise (&gt;= 0; the same seed gives the same noise)" causality="parameter" variability="fixed">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="ideal" valueReference="47" description="Ideal plant (infinite bandwidth): after each step the joints are at the command, at rest" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="kinematics_file" valueReference="48" description="Exoskeleton kinematic model file (segments, joint and velocity limits), relative to the FMU's resources/ folder" causality="parameter" variability="fixed">
      <String start="kinematics.toml"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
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
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
