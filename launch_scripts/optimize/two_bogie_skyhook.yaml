# The per-bogie skyhook damping that gives the Manchester coach (two_bogie_random: 40 m/s on FRA
# class 4 track, 20 kN actuators) its smoothest centre floor, as the mean Wb-weighted RMS over 20
# track realisations, the RMS actuator force kept at or below 8 kN:
#   wagon optimize launch_scripts/optimize/two_bogie_skyhook.yaml --out runs/skyhook_tuned.yaml
base: ../scenarios/two_bogie_random.yaml
run: skyhook
parameters:
  runs.skyhook.controller.damping: {from: 1.0e3, to: 1.0e7, scale: log}   # N·s/m, starts at the base's 60 kN·s/m
seeds: 20                       # track.seed 1..20
objective: floor_centre.wb_rms  # m/s²
constraints:
  actuator_front.force_rms: {max: 8.0e3}   # N
  actuator_rear.force_rms: {max: 8.0e3}    # N
max_iterations: 40
