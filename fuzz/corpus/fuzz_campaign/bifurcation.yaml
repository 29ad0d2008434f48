# Bifurcation diagram of the paper's span with its bumper under harmonic base excitation
# (PHYSICS.md par. 10): 200 frequencies around the first modes, each run from rest for 100
# forcing periods of transient and 100 sampled ones. Query the diagram with
#   vida bifurcation --db bifurcation.db --csv diagram.csv --svg diagram.svg
campaign: {name: bifurcation}

model:
  pipe: {outer_diameter: 0.2731, inner_diameter: 0.2639, inertia: 3.4977e-5,
         youngs_modulus: 200.0e9, density: 7800, span: 12.0, elements: 8}
  supports:
    - {node: 1, stiffness: 8.95e6, mass: 11440}
    - {node: 9, stiffness: 8.95e6, mass: 11440}
  damping: {rayleigh: {ratio: 0.02, modes: [1, 3]}}
  bumper: {node: 5, v_min: 1.0e-4}

design:
  type: bifurcation
  gap: 0.02             # m
  cor: 0.6
  sweep: frequency      # or amplitude
  frequency: [3.5, 5.5] # Hz, the swept range
  amplitude: 1.0        # m/s^2, ground acceleration amplitude
  points: 200
  transient_periods: 100
  kept_periods: 100
  samples_per_period: 256

integrator: {type: exact}

execution: {heartbeat_s: 1.0, liveness: 3, lease_s: 600, max_attempts: 3, batch_size: 256}
