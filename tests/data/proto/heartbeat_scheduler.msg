vida/1 HEARTBEAT
{}
