vida/2 HEARTBEAT
{}
