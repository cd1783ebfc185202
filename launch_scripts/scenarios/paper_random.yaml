# The paper's coach (Table 6.1) on FRA class 4 random track at 30 m/s instead of the 1 m steps:
# a ride rather than a test input, passive against the paper's PID (its Ziegler-Nichols gains on
# the paper coupling). The base of the sweep examples (launch_scripts/sweeps/).
name: paper_random
description: paper coach, FRA class 4 track at 30 m/s; passive vs PID (paper's gains, paper coupling)
duration: 20.0          # s of sim time
physics_step: 1.0e-4    # s
control_period: 1.0e-3  # s
track:
  kind: random
  psd: { standard: fra, class: 4 }
  seed: 1
  speed: 30.0           # m/s
runs:
  - name: passive
    coupling: passive
  - name: pid
    coupling: paper
    controller:
      gains: { kp: 269.4, ki: 4397.47, kd: 4.1263 }
      feedback: accelerometer
