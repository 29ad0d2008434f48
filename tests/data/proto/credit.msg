vida/4 CREDIT
{"credit": 32}
