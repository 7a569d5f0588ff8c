<?xml version="1.0" encoding="UTF-8"?>
<!-- Rendered by freexo-fmu (fmu/src/vars.rs) from the variable table; do not edit by hand: run `cargo xtask fmu` or `cargo xtask render`. -->
<fmiModelDescription fmiVersion="2.0" modelName="freexo" guid="{5f1a3c2e-7b9d-4e61-9a0c-f2e7d4b81c07}" description="FREE exoskeleton controller: MLS-SVR shoulder-girdle prediction + CTPPG-IK, one solve per 1 ms tick" generationTool="freexo-fmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="freexo" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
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
    <ScalarVariable name="target_px" valueReference="0" description="Wrist target position x (forward), thorax/base frame, m" causality="input" variability="continuous">
      <Real unit="m" start="-1.0842457036910195e-16"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="target_py" valueReference="1" description="Wrist target position y (up), thorax/base frame, m" causality="input" variability="continuous">
      <Real unit="m" start="-0.56"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="target_pz" valueReference="2" description="Wrist target position z (right), thorax/base frame, m" causality="input" variability="continuous">
      <Real unit="m" start="0.19000000000000009"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="target_qw" valueReference="3" description="Wrist target orientation, unit quaternion w (scalar part), thorax/base frame" causality="input" variability="continuous">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="target_qx" valueReference="4" description="Wrist target orientation, unit quaternion x, thorax/base frame" causality="input" variability="continuous">
      <Real start="-6.337968064412364e-17"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="target_qy" valueReference="5" description="Wrist target orientation, unit quaternion y, thorax/base frame" causality="input" variability="continuous">
      <Real start="9.142332592859138e-17"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="target_qz" valueReference="6" description="Wrist target orientation, unit quaternion z, thorax/base frame" causality="input" variability="continuous">
      <Real start="-7.643849536411671e-17"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="enable" valueReference="7" description="Run the controller each tick; false holds the last outputs (status 4)" causality="input" variability="discrete">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="use_measured_theta" valueReference="8" description="Warm-start each tick from measured_theta_1..7 instead of the last solution" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="measured_theta_1" valueReference="9" description="Measured joint angle 1 (girdle elevation) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="measured_theta_2" valueReference="10" description="Measured joint angle 2 (girdle protraction) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="measured_theta_3" valueReference="11" description="Measured joint angle 3 (GH joint 1) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="measured_theta_4" valueReference="12" description="Measured joint angle 4 (GH joint 2) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="measured_theta_5" valueReference="13" description="Measured joint angle 5 (GH joint 3) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="measured_theta_6" valueReference="14" description="Measured joint angle 6 (elbow flexion) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="measured_theta_7" valueReference="15" description="Measured joint angle 7 (forearm pronation/supination) for warm start, rad" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="use_humerus_input" valueReference="16" description="Take the humerus angles from humerus_phi_po_in/_az_in instead of the exoskeleton's upper arm (FK of the last solution)" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="humerus_phi_po_in" valueReference="17" description="Measured humerus polar angle phi_po (CONVENTIONS.md), rad; used when use_humerus_input" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="humerus_phi_az_in" valueReference="18" description="Measured humerus azimuth phi_az (CONVENTIONS.md), rad; used when use_humerus_input" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="theta_1" valueReference="19" description="Joint angle 1 = girdle elevation (theta_1 = phi_ed by construction), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="theta_2" valueReference="20" description="Joint angle 2 = girdle protraction (theta_2 = phi_pr by construction), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="theta_3" valueReference="21" description="Joint angle 3 (GH joint 1, MDH), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="theta_4" valueReference="22" description="Joint angle 4 (GH joint 2, MDH), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="theta_5" valueReference="23" description="Joint angle 5 (GH joint 3, MDH), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="theta_6" valueReference="24" description="Joint angle 6 (elbow flexion, MDH), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="theta_7" valueReference="25" description="Joint angle 7 (forearm pronation/supination, MDH), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="phi_ed" valueReference="26" description="Predicted girdle elevation after the causal low-pass (the IK's target for theta_1), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="phi_pr" valueReference="27" description="Predicted girdle protraction after the causal low-pass (the IK's target for theta_2), rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="phi_po" valueReference="28" description="Humerus polar angle used as MLS-SVR input this tick, rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="phi_az" valueReference="29" description="Humerus azimuth used as MLS-SVR input this tick, rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="orientation_error" valueReference="30" description="Norm of the rotation vector of R_target * R_current^T after the solve, rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="position_error" valueReference="31" description="Norm of p_target - p_current (wrist centre) after the solve, m" causality="output" variability="continuous" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="girdle_error_1" valueReference="32" description="phi_ed - theta_1 (girdle target minus joint) after the solve, rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="girdle_error_2" valueReference="33" description="phi_pr - theta_2 (girdle target minus joint) after the solve, rad" causality="output" variability="continuous" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="iterations" valueReference="34" description="CTPPG-IK iterations used by the last tick" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="status" valueReference="35" description="Tick outcome: 0 no tick yet, 1 converged (all tolerances met, or orientation and girdle met and the position update stalled), 2 not converged (iteration cap, stall or numerical failure; outputs are the last iterate), 3 invalid input (outputs held), 4 disabled (outputs held)" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="converged" valueReference="36" description="True when the last tick converged (status 1)" causality="output" variability="discrete" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="gain_k" valueReference="37" description="Girdle gain k in (0, 2): one iteration moves theta_1,2 by k (theta_hat - theta) (descent; the product of the paper's two gains, erratum 1; 1 = paper)" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="damping_orientation" valueReference="38" description="Largest DLS damping lambda_max (= switch-on threshold epsilon on sigma_min) of the orientation step, rad/rad" causality="parameter" variability="fixed">
      <Real start="0.05"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="damping_position" valueReference="39" description="Largest DLS damping lambda_max (= switch-on threshold epsilon on sigma_min) of the position step, m/rad" causality="parameter" variability="fixed">
      <Real start="0.002"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="tol_orientation" valueReference="40" description="Orientation error tolerance, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="1e-6"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="tol_girdle" valueReference="41" description="Girdle joint tolerance max |theta_1,2 - theta_hat|, rad (paper 4.3: 3.5e-3)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0035"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="tol_position" valueReference="42" description="Position error tolerance, m (position is least squares on what orientation and girdle leave)" causality="parameter" variability="fixed">
      <Real unit="m" start="1e-6"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="tol_step" valueReference="43" description="Stall test: the solve stops when max |delta theta| of a step falls below this, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="1e-7"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="max_step" valueReference="44" description="Largest joint change per iteration (inf-norm; the step is scaled down), rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.5"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="max_iterations" valueReference="45" description="CTPPG-IK iteration cap per tick" causality="parameter" variability="fixed">
      <Integer start="50"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="velocity_window" valueReference="46" description="Limit each tick's joint change to the kinematic model's velocity limits times 1 ms" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="theta_min_1" valueReference="47" description="Lower limit of joint 1, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="-0.35"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="theta_min_2" valueReference="48" description="Lower limit of joint 2, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="-0.6"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="theta_min_3" valueReference="49" description="Lower limit of joint 3, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="-3.14"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="theta_min_4" valueReference="50" description="Lower limit of joint 4, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="-0.7489367350811847"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="theta_min_5" valueReference="51" description="Lower limit of joint 5, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="-3.14"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="theta_min_6" valueReference="52" description="Lower limit of joint 6, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="theta_min_7" valueReference="53" description="Lower limit of joint 7, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="-1.5"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="theta_max_1" valueReference="54" description="Upper limit of joint 1, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.7"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="theta_max_2" valueReference="55" description="Upper limit of joint 2, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.5"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="theta_max_3" valueReference="56" description="Upper limit of joint 3, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="3.14"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="theta_max_4" valueReference="57" description="Upper limit of joint 4, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="1.6926559185086083"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="theta_max_5" valueReference="58" description="Upper limit of joint 5, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="3.14"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="theta_max_6" valueReference="59" description="Upper limit of joint 6, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="2.5"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="theta_max_7" valueReference="60" description="Upper limit of joint 7, rad" causality="parameter" variability="fixed">
      <Real unit="rad" start="1.5"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="filter_cutoff" valueReference="61" description="Cutoff of the causal Butterworth low-pass on the predicted girdle angles, Hz (&lt;= 0 disables; erratum 7: the paper's zero-phase 15 Hz filter is offline only)" causality="parameter" variability="fixed">
      <Real unit="Hz" start="15.0"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="filter_order" valueReference="62" description="Order of that Butterworth filter (1..12)" causality="parameter" variability="fixed">
      <Integer start="2"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="quaternion_tolerance" valueReference="63" description="Accepted | |q| - 1 |; within it q is normalised, beyond it the input is invalid (outputs held, fmi2Warning)" causality="parameter" variability="fixed">
      <Real start="0.001"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="model_file" valueReference="64" description="MLS-SVR model file, relative to the FMU's resources/ folder" causality="parameter" variability="fixed">
      <String start="mlssvr.json"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="kinematics_file" valueReference="65" description="Exoskeleton kinematic model file, relative to the FMU's resources/ folder" causality="parameter" variability="fixed">
      <String start="kinematics.toml"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
