"""Traffic between robots: space claims, the wait-for graph, giving way (YIELD, PASS, making way,
queueing at a station) and deadlocks, carried out each rules tick by the traffic stage."""
