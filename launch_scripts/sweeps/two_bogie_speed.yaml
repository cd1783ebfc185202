# The Manchester coach's centre-floor comfort against speed on FRA class 4 track, for the passive
# coach and the three controllers of two_bogie_random, over 4 track realisations:
#   wagon sweep launch_scripts/sweeps/two_bogie_speed.yaml --out runs/two_bogie_speed --plot figs
base: ../scenarios/two_bogie_random.yaml
axes:
  speed: {from: 20, to: 60, step: 10}   # m/s
seeds: 4                                # track.seed 1..4
