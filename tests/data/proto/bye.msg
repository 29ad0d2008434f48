vida/4 BYE
{"reason": "campaign complete"}
