# The paper's campaign (configs/paper-emulation.yaml: its model, records, CCD, IDA and
# fragility) under every modelling choice the paper leaves unstated, as variants of one campaign
# (docs/variants.md): which design would an engineer choose under each, and which choice holds up
# under all of them?
# - Damping: the paper says only "proportional Rayleigh damping". Four fits of 2 %: at modes 1
#   and 3 (vida's configs), at modes 1 and 2, at mode 1 and 47.29 Hz (mode 5), and
#   mass-proportional only (alpha = 2 zeta omega_1 = 0.04 x 2 pi x 4.3558 Hz = 1.09472 1/s; beta 0).
# - The impact law: nodal_velocity (v+ = -COR v- on the bumper node's entry, as the paper's
#   MATLAB most likely did) or mass_impulse (vida's default; docs/impact-laws.md).
# - The count that is O2 and the fragility EDP: n_contact_steps at 1e-5 s (a fixed-step code's
#   flips, docs/demands.md par. 2a) or n_imp (rebounds at >= 1 mm/s).
# 4 x 2 x 2 = 16 variants; the two counts of one damping and law share their simulations (only
# the stages differ), so 8 sets of simulations run. Then every variant's IDA runs the designs the
# others chose, and decision_robustness says what each choice costs under every variant.
#
#   vida run configs/paper-variants.yaml                 # paper-variants.db + paper-variants.variants/
#   vida run configs/paper-variants.yaml --records DIR   # the records under another folder
#   sqlite3 paper-variants.db "SELECT * FROM decision_robustness"
#
# The base below is configs/paper-emulation.yaml (its comments say why each value).
campaign: {name: paper-variants}

model:
  pipe: {outer_diameter: 0.2731, inner_diameter: 0.2639, inertia: 3.4977e-5,
         youngs_modulus: 200.0e9, density: 7800, span: 12.0, elements: 8}
  supports:
    - {node: 1, stiffness: 8.95e6, mass: 11440}
    - {node: 9, stiffness: 8.95e6, mass: 11440}
  damping: {rayleigh: {ratio: 0.02, modes: [1, 3]}}
  # count_dt: the fixed step whose flips n_contact_steps counts (the paper's ~1e-5 s).
  bumper: {node: 5, v_min: 1.0e-4, count_dt: 1.0e-5}

records:
  root: ../../shared/records    # relative to this file; --records overrides it
  # The spectrum the set stands for (Priolo Gargallo, 2475 years, rock): drawn in the report.
  target: {ntc: {ag: 0.551, f0: 2.339, tc_star: 0.547, soil: A}}
  files:
    - Victoria_Mexico_1980/RSN265_1.AT2   # 1. Victoria Mexico
    - Loma_Prieta_1989/RSN753_LOMAP_CLS000.AT2   # 2. Loma Prieta
    - Northridge_1994/RSN1084_NORTHR_SCS052.AT2   # 3. Northridge-01 (IDA)
    - Friuli_1976/RSN125_FRIULI.A_A-TMZ000.AT2   # 4. Montenegro (IDA)
    - {path: Erzincan_1992/erzikan.txt, format: text, units: cm/s2, dt: 0.005, column: 1}   # Erzincan
    - Imperial_Valley_1979/RSN181_IMPVALL.H_H-E06140.AT2   # 6. South Iceland (IDA)
    - LAquila_2009/16833_H1.cor.acc   # 7. L'Aquila Mainshock (IDA)
    - Loma_Prieta_1989/RSN754_LOMAP_CLD195.AT2   # 8. Loma Prieta
    - Landers_1992/RSN879_LANDERS_LCN260.AT2   # 9. Landers (IDA)
    - Imperial_Valley_1979/RSN171_IMPVALL.H_H-EMO000.AT2   # 10. South Iceland (IDA)
    - LAquila_2009/16837_H1.cor.acc   # 11. L'Aquila Mainshock (IDA)
    - LAquila_2009/16833_H2.cor.acc   # 12. L'Aquila Mainshock (IDA)

intensity: {measure: sa_t1}

design:
  type: ccd
  variant: face_centered
  center_points: 1
  factors:
    gap: [0.040, 0.080]   # m (Table 1)
    cor: [0.01, 0.99]
    sa: [0.6, 3.4]        # g

integrator: {type: exact, impact_law: nodal_velocity}   # see the header

stages:
  # O2 is the fixed-step flip count (docs/demands.md § 2a), the paper's most likely count.
  surrogate: {trend: quadratic, kernel: gaussian, starts: 8, o2: n_contact_steps}
  pareto: {grid: 41, sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]}      # Figs. 9-13
  # Not in the paper: 30 new designs simulated under every record check both surrogates out of
  # sample (surrogate_validation; a warning when Q² < 0.5 or coverage < 80 %). docs/surrogate.md.
  validation: {points: 30, seed: 1}
  ida:
    pick: 3                                                     # three designs from the front
    records: [RSN1084_NORTHR_SCS052.AT2, RSN125_FRIULI.A_A-TMZ000.AT2, RSN181_IMPVALL.H_H-E06140.AT2, 16833_H1.cor.acc, RSN879_LANDERS_LCN260.AT2, RSN171_IMPVALL.H_H-EMO000.AT2, 16837_H1.cor.acc, 16833_H2.cor.acc]  # the 8 marked * in Table 2
    sa: {from: 0.25, to: 7.5, count: 30}
    # The paper's Optimal solutions #1-#3 (Fig. 14) run beside each variant's own picks: every
    # variant scores them, so decision_robustness says what the paper's choice costs under each.
    also: [[0.064, 0.49], [0.058, 0.52], [0.080, 0.39]]
  fragility:
    edp: n_contact_steps
    window: 3
    thresholds: {from: 100, to: 3000, count: 30}
    method: moments                                             # Eqs. (21)-(22)
    sa_range: [0.25, 7.5]                                       # g: the IDA's levels

variants:
  - {name: m13-nv-steps}
  - {name: m13-nv-nimp, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: m13-mi-steps, integrator: {impact_law: mass_impulse}}
  - {name: m13-mi-nimp, integrator: {impact_law: mass_impulse}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: m12-nv-steps, model: {damping: {rayleigh: {modes: [1, 2]}}}}
  - {name: m12-nv-nimp, model: {damping: {rayleigh: {modes: [1, 2]}}}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: m12-mi-steps, model: {damping: {rayleigh: {modes: [1, 2]}}}, integrator: {impact_law: mass_impulse}}
  - {name: m12-mi-nimp, model: {damping: {rayleigh: {modes: [1, 2]}}}, integrator: {impact_law: mass_impulse}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: to47-nv-steps, model: {damping: {rayleigh: {modes: null, frequencies: [4.3558, 47.29]}}}}
  - {name: to47-nv-nimp, model: {damping: {rayleigh: {modes: null, frequencies: [4.3558, 47.29]}}}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: to47-mi-steps, model: {damping: {rayleigh: {modes: null, frequencies: [4.3558, 47.29]}}}, integrator: {impact_law: mass_impulse}}
  - {name: to47-mi-nimp, model: {damping: {rayleigh: {modes: null, frequencies: [4.3558, 47.29]}}}, integrator: {impact_law: mass_impulse}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: mass-nv-steps, model: {damping: {rayleigh: {modes: null, alpha: 1.09472, beta: 0}}}}
  - {name: mass-nv-nimp, model: {damping: {rayleigh: {modes: null, alpha: 1.09472, beta: 0}}}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
  - {name: mass-mi-steps, model: {damping: {rayleigh: {modes: null, alpha: 1.09472, beta: 0}}}, integrator: {impact_law: mass_impulse}}
  - {name: mass-mi-nimp, model: {damping: {rayleigh: {modes: null, alpha: 1.09472, beta: 0}}}, integrator: {impact_law: mass_impulse}, stages: {surrogate: {o2: n_imp}, fragility: {edp: n_imp}}}
