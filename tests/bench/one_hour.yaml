# One hour at 1 kHz on a random track (FRA class 4 at 30 m/s), the PID run only: the bag that
# tests/bench/bags.sh analyses (issue 4: `wagon_bag analyze` of a one-hour, 1 kHz bag).
name: one_hour
description: one hour of the ZN-tuned PID on the physical coupling over an FRA class 4 track at 30 m/s
duration: 3600.0
physics_step: 1.0e-4
control_period: 1.0e-3
settle_after: 0.0
settling_band: 0.02
track:
  kind: random
  psd:
    standard: fra
    class: 4
  seed: 1
  speed: 30
runs:
  - name: pid
    coupling: physical
    controller:
      tune: classic_pid
