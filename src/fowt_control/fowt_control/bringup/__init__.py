"""Starting the graph: the `fowt launch` supervisor (and, beside the package, launch/fowt.launch.py).

It lives in fowt_control because it starts nodes of every package: dependencies point down."""
