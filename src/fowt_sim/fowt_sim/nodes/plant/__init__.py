"""The plant node's parts, which `nodes.plant_node.PlantNode` composes: `inputs` (the wave,
wind and command subscriptions, what a message may carry), `supervision` (the inputs by stamp,
the presence of their senders, the watchdog), `stepping` (the step grid, when a step runs, per
mode), `outputs` (the messages of step k: outputs, /clock, markers), `diagnostics` (the
counters, the /diagnostics values and status, the closing line and exit status)."""
