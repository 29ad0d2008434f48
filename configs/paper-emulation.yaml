# The paper's most likely setting (docs/paper-comparison.md): its workflow (configs/paper.yaml:
# same model, records, CCD and stages) with the impact law and the count its MATLAB most likely
# used.
# - The impact law is `nodal_velocity`: an impact flips only the bumper node's velocity
#   (v+ = -COR v-, Eq. 10 applied to that one entry of xdot). configs/paper-nodal.yaml and
#   docs/impact-laws.md say why.
# - The count is `n_contact_steps` at 1e-5 s, the flips a fixed-step code with "instantaneous
#   and finite duration contact" makes: one per rebound, and one per step while the node rests
#   on its bumper (docs/demands.md § 2a). It is O2 and the fragility EDP, with the paper's
#   thresholds (100 to 3000). It is not a count of impacts: n_imp stays in every row beside it.
# - The volume (Eq. 23) is taken over the IDA's range, Sa 0.25 to 7.5 g, stated as
#   fragility.sa_range. The paper does not state its range, and the volume changes ~3x with it.
#
#   vida run configs/paper-emulation.yaml                 # database paper-emulation.db
#   vida run configs/paper-emulation.yaml --records DIR   # the same files under another folder
#
# Half a rack unit (k_v/2 = 8.95 MN/m, m_pr/2 = 11,440 kg) at each end keeps the rack
# frequency at 4.45 Hz and gives T1 ~ 0.23 s, as in configs/paper.yaml.
campaign: {name: paper-emulation}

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
  fragility:
    edp: n_contact_steps
    window: 3
    thresholds: {from: 100, to: 3000, count: 30}
    method: moments                                             # Eqs. (21)-(22)
    sa_range: [0.25, 7.5]                                       # g: the IDA's levels
