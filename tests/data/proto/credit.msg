vida/3 CREDIT
{"credit": 32}
