vida/3 BYE
{"reason": "campaign complete"}
