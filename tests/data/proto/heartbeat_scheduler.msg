vida/3 HEARTBEAT
{}
