"""What every FOWT node shares, one idea a module: `qos` (writers faster than real time),
`outbox` (publishing without losing a sample), `spec` (a parameter table's entry, ROS-free),
`parameters` (declared with descriptors, refused with a reason), `rejections` (bad messages
counted, never fatal), `samples` (an input's samples by stamp), `presence` (whether its sender
is there), `process` (the stop flag, the executor, the main() of a process of one node or
several), `early_stop` (a stop signal that comes while a node process still imports, kept for
the stop flag)."""
