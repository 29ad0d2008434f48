vida/2 CREDIT
{"credit": 32}
