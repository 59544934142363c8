# The paper's force distributor (§5: minimise sum c^k |required - actual|, per-leg
# limits only) against the default mode (unilateral normal forces, the friction
# pyramid in the program, a small cost on tangential force), on rough ground (3 cm,
# seeded: each seed is another terrain) and on an icy patch (mu 0.1 between x = 10 and
# 16 m that the distributor does not know about, on ground 1 cm uneven, seeded).
#
#   gaitflow sweep lp_modes --out runs/sweeps/lp_modes
name: lp_modes
description: paper-mode LP against the default (friction) mode on rough and icy ground
base: ../dog_walk.yaml
duration: 12.0
variants:
  friction: {description: the default mode, set: {lp.mode: friction}}
  paper: {description: the paper's program as written, set: {lp.mode: paper}}
axes:
  ground:
    cases:
      rough:
        base: ../dog_rough.yaml
        set:
          terrain: {kind: rough, std: 0.03, correlation_length: 0.4, seed: "${seed}", extent: [-3.0, 20.0, -5.0, 5.0],
                    resolution: 0.05, flat_region: [-3.0, 1.0, -5.0, 5.0]}
      icy:
        base: ../dog_ice.yaml
        set:
          terrain: {kind: rough, std: 0.01, correlation_length: 0.4, seed: "${seed}", extent: [-3.0, 30.0, -5.0, 5.0],
                    resolution: 0.05, flat_region: [-3.0, 1.0, -5.0, 5.0]}
seeds: [0, 1, 2]
metrics:
  - fell
  - slip_fraction
  - {lp_residual: lp_residual.mean}
  - {lp_residual_p95: lp_residual.p95}
  - jams
  - mean_speed
timeout_s: 300
plots:
  - {variants: [fell, slip_fraction, lp_residual], by: ground, log: [lp_residual], file: lp_modes.png}
