vida/4 FAILURE
{"job": "3f2a9c0d5e8b417a9d6c2b1e0f4a7c88", "retryable": false, "message": "simulation failed: event cascade at t = 12.5 s", "credit": 1}
