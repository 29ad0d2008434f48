vida/3 REFUSE
{"reason": "protocol version 2 is not supported (this is version 1)"}
