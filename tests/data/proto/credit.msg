vida/1 CREDIT
{"credit": 32}
