# The single span of Aloschi, Andreotti & Bursi (2023), PHYSICS.md par. 3.
# SI units. Half a rack unit (k_v/2 = 8.95 MN/m, m_pr/2 = 11,440 kg) at each end keeps the
# rack frequency at 4.45 Hz and gives T1 ~ 0.23 s. Delete the two `mass:` entries for the
# springs-only variant (T1 ~ 0.19 s).
model:
  pipe: {outer_diameter: 0.2731, inner_diameter: 0.2639, inertia: 3.4977e-5,
         youngs_modulus: 200.0e9, density: 7800, span: 12.0, elements: 8}
  supports:
    - {node: 1, stiffness: 8.95e6, mass: 11440}
    - {node: 9, stiffness: 8.95e6, mass: 11440}
  damping: {rayleigh: {ratio: 0.02, modes: [1, 3]}}
  bumper: {node: 5, v_min: 1.0e-4}
