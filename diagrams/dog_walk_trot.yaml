# Speed ramped 0 -> 2.5 -> 0 m/s: the dog walks, switches to a trot inside the speed band
# of its creature file (walk up to 1.25 m/s, trot from 1.0 m/s: the overlap is the
# hysteresis), trots, and walks again as it slows down (§7: "the dog automatically switches
# between them, depending on its speed").
name: dog_walk_trot
extends: dog_walk.yaml
blocks:
  command: {params: {speed: [[0.0, 0.0], [1.0, 0.3], [8.0, 2.5], [12.0, 2.5], [19.0, 0.3], [22.0, 0.3]]}}
simulation: {duration: 22.0}
