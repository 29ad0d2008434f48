vida/4 HEARTBEAT
{}
