vida/1 RESULT
{"results": [{"job": "3f2a9c0d5e8b417a9d6c2b1e0f4a7c88", "n_imp": 948, "n_contacts": 92, "e_in": 22399.5, "e_dam": 22302.7, "e_imp": 96.72, "e_tot": 22399.42, "o1": 0.004318, "max_abs_disp": 0.064, "energy_balance_residual": 2.8e-14, "contact_time": 0.41, "decay_time": 3.3, "cpu_s": 0.0092}], "credit": 1}
