vida/4 REFUSE
{"reason": "protocol version 2 is not supported (this is version 1)"}
