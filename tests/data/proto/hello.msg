vida/4 HELLO
{"worker": "rack-01:4242", "host": "rack-01", "pid": 4242, "threads": 16}
