vida/4 DRAIN
{"returned": ["3f2a9c0d5e8b417a9d6c2b1e0f4a7c88"]}
