vida/1 BYE
{"reason": "campaign complete"}
