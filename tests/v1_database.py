#!/usr/bin/env python3
"""Turns a copy of a campaign database into one as vida-engine 0.1 wrote it (schema version 1):
the results table without the columns of version 2, the views of version 1, no result_totals
(version 4), the engine 0.1.0.
Usage: v1_database.py FROM.db TO.db"""
import shutil
import sqlite3
import sys

# The columns schema version 2 added (engine/dynamics/result_schema.h, since = 2).
V2_COLUMNS = ["n_imp_all", "n_episodes", "max_impact_speed_ms", "impulse_sum_ns", "max_bending_stress_pa",
              "max_support_force_n", "n_energy_gain", "e_gain_j"]

# The views of schema version 1 (store/schema.sql.h before version 2).
V1_VIEWS = """
CREATE VIEW results_view AS
  SELECT j.id AS job_id, j.stage, j.design_point, j.point_kind,
         j.gap_m AS gap, j.cor, j.sa_g AS sa, j.scale_factor,
         rec.name AS record, j.record_hash,
         r.n_imp, r.n_contacts, r.e_in_j AS e_in, r.e_dam_j AS e_dam, r.e_imp_j AS e_imp,
         r.e_tot_j AS e_tot, r.o1, r.n_imp AS o2, r.max_abs_disp_m AS max_abs_disp,
         r.energy_balance_residual, r.cpu_s, r.worker, j.attempts
  FROM results r JOIN jobs j ON j.seq = r.job_seq LEFT JOIN records rec ON rec.hash = j.record_hash;
CREATE VIEW design_means AS
  SELECT stage, design_point, point_kind, gap, cor, sa,
         count(*) AS records, avg(o1) AS mean_o1, avg(n_imp) AS mean_n_imp,
         avg(max_abs_disp) AS mean_max_abs_disp, min(n_imp) AS min_n_imp, max(n_imp) AS max_n_imp
  FROM results_view GROUP BY stage, design_point;
CREATE VIEW ida_curves AS
  SELECT d.design, d.gap, d.cor, rec.name AS record, j.record_hash, j.sa_g AS sa,
         r.n_imp, r.max_abs_disp_m AS max_abs_disp, r.o1, j.id AS job_id
  FROM jobs j JOIN results r ON r.job_seq = j.seq
       JOIN ida_designs d ON d.gap = j.gap_m AND d.cor = j.cor
       LEFT JOIN records rec ON rec.hash = j.record_hash
  WHERE j.stage = 'ida';
CREATE VIEW worker_throughput AS
  SELECT w.id AS worker, w.host, w.threads, w.status, count(r.job_id) AS jobs_done,
         sum(r.cpu_s) AS cpu_s,
         CASE WHEN max(r.received_at) > min(r.received_at)
              THEN (count(r.job_id) - 1) / (max(r.received_at) - min(r.received_at)) END AS jobs_per_s,
         w.last_seen
  FROM workers w LEFT JOIN results r ON r.worker = w.id GROUP BY w.id;
"""

src, dst = sys.argv[1:3]
shutil.copyfile(src, dst)
c = sqlite3.connect(dst)
c.executescript("DROP VIEW ida_curves; DROP VIEW design_means; DROP VIEW results_view; "
                "DROP VIEW worker_throughput; DROP TABLE result_totals; " +
                "".join(f"ALTER TABLE results DROP COLUMN {col}; " for col in V2_COLUMNS) + V1_VIEWS +
                "UPDATE meta SET value = '1' WHERE key = 'schema_version'; "
                "UPDATE campaign SET engine_version = 'vida-engine 0.1.0';")
c.commit()
c.execute("PRAGMA journal_mode=DELETE")
c.close()
