vida/4 JOB
{"jobs": [{"id": "3f2a9c0d5e8b417a9d6c2b1e0f4a7c88", "kind": "simulation", "record": "a41487ba5c2e0c2b1d3f4e5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5d6e7f8", "gap": 0.064, "cor": 0.49, "sa": 1.3, "scale": 2.8123456789}]}
