# Written by: wagon params paper --run pid  (the paper's PID run; regenerate after changing the scenario)
/track_input:
  ros__parameters:
    kind: steps
    step_times:
    - 0.0
    - 5.0
    - 10.0
    - 15.0
    amplitudes:
    - 1.0
    - 1.0
    - 1.0
    - 1.0
/wagon_plant:
  ros__parameters:
    coach_mass: 32000.0
    bogie_mass: 2615.0
    wheel_mass: 1500.0
    secondary_stiffness: 5800000.0
    secondary_damping: 60000.0
    primary_stiffness: 7000000.0
    primary_damping: 40000.0
    wheel_stiffness: 35000000.0
    coupling: paper
    actuator_bandwidth_hz: 0.0
    force_limit: 0.0
    stroke_limit: 0.0
    physics_step: 0.0001
    control_period: 0.001
    duration: 20.0
    stepping: lockstep
    wait_for_subscribers: 0
    busy_wait: 0.0
    on_divergence: stop
/pid_controller:
  ros__parameters:
    kp: 269.4
    ki: 4397.47
    kd: 4.1263
    output_limit: 0.0
    anti_windup: clamping
    tracking_time: 0.01
    derivative_filter_time: 0.0
    derivative_on: error
    setpoint: 0.0
    actuator_gain: 0.0
    secondary_damping: 60000.0
    feedback: accelerometer
    leak_cutoff_hz: 0.0
    control_period: 0.001
