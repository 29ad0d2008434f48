vida/2 BYE
{"reason": "campaign complete"}
