"""The plant node's parts, which `nodes.plant_node.PlantNode` composes: `supervision` (the
inputs by stamp, the presence of their senders, the watchdog), `stepping` (when a step runs,
per mode), `diagnostics` (the counters, the /diagnostics status, the closing line)."""
