# A small campaign that runs in seconds on records vida synthesises itself (spectrum-compatible
# with the NTC spectrum of Priolo Gargallo, 2475 years): the paper's span, a face-centred CCD
# over the paper's bounds, 4 records -> 60 simulations.
campaign: {name: demo}

model:
  pipe: {outer_diameter: 0.2731, inner_diameter: 0.2639, inertia: 3.4977e-5,
         youngs_modulus: 200.0e9, density: 7800, span: 12.0, elements: 8}
  supports:
    - {node: 1, stiffness: 8.95e6, mass: 11440}
    - {node: 9, stiffness: 8.95e6, mass: 11440}
  damping: {rayleigh: {ratio: 0.02, modes: [1, 3]}}
  bumper: {node: 5, v_min: 1.0e-4}

records:
  synthetic:
    count: 4
    seed: 1
    duration: 30      # s
    dt: 0.005         # s
    target: {ntc: {ag: 0.551, f0: 2.339, tc_star: 0.547, soil: A}}

intensity: {measure: sa_t1}   # Sa(T1), 5 % damping, in g

design:
  type: ccd
  variant: face_centered
  center_points: 1
  factors:
    gap: [0.040, 0.080]   # m
    cor: [0.01, 0.99]
    sa: [0.6, 3.4]        # g

integrator: {type: exact}

execution: {heartbeat_s: 1.0, liveness: 3, lease_s: 600, max_attempts: 3, batch_size: 256}

stages:
  surrogate: {trend: quadratic, kernel: gaussian, starts: 8}
  pareto: {grid: 41, sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]}
  ida:
    pick: 3                           # designs spread along the global front
    sa: {from: 0.25, to: 4.0, count: 12}
  fragility:
    edp: n_imp
    window: 3                         # moving average over Sa levels
    thresholds: {from: 50, to: 1000, count: 20}
    method: moments                   # or mle (records that never reach a threshold censored)
