vida/4 WELCOME
{"campaign": "paper", "heartbeat_s": 1.0, "liveness": 3, "prefetch_per_thread": 2, "model": {"pipe": {"span": 12.0}}, "integrator": {"integrator": "exact"}}
