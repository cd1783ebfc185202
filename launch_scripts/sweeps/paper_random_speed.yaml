# The paper coach's comfort against speed on FRA class 4 track, passive and PID, over 10 track
# realisations: wagon sweep launch_scripts/sweeps/paper_random_speed.yaml --out runs/speed_sweep
base: ../scenarios/paper_random.yaml
axes:
  track.speed: {from: 10, to: 50, step: 10}   # m/s
seeds: 10                                     # track.seed 1..10
combine: grid
