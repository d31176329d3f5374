"""`fowt launch`: the ROS 2 graph as separate processes, supervised without ROS.

    fowt launch --mode realtime|fast|lockstep --duration S [--controller LAW|none]
                [--control-period S] [--exchange-period S] [--compose] [--record FILE.mcap [--overwrite]]
                [--params FILE] [--dt S]
                [--real-time-factor X] [--command-timeout S] [--allow-fallback] [--domain-id N]
                [--discovery-range LOCALHOST|SUBNET|OFF|SYSTEM_DEFAULT] [--timeout S]
                [--nodes plant,disturbance,controller,recorder] [--transport default|udp]
                [--print-commands] + the disturbance flags of fowt simulate

Everything is validated before anything starts (a bad flag or parameter file: one line,
exit 2). Then recorder (if any), disturbance, controller and plant start, each as
`python -m <module>` in its own process group, ended with this supervisor however it ends
(fowt_sim.child_process; with --compose the controller shares the
plant's process, `fowt_control.nodes.container`), so a Ctrl-C in the terminal reaches only
this supervisor and the nodes stop in the order chosen here: the recorder last, so it
receives everything and closes its file. The run ends when the plant has simulated the
duration (it exits 0 by itself), on SIGINT/SIGTERM, or when any node fails or exits early
(a run without its controller is not the run asked for); every node then
gets SIGINT, SIGTERM, SIGKILL in turn. Exit status: 0 done, 1 a node failed (named, with
the reason a node gave, e.g. "not deterministic: N steps on fallback"), 2 bad arguments
(also a configuration a node refused at start, such as a deck OpenFAST does not accept),
130/143 interrupted. This module imports no rclpy: it runs anywhere
the core does, and the nodes bring ROS in themselves.

With --nodes only those nodes start: the graph split over hosts, each host launching its part
with the same flags (docs/guides/hil.md, "Two computers"); a part without the plant runs
until a signal (exit 130/143 then) or until one of its nodes ends.
"""

from __future__ import annotations

import sys

from fowt_msgs_py import transport
from fowt_sim.commandline import guarded
from fowt_sim.progress import Progress

from .graph import build_children, child_env, format_commands
from .options import PROG, build_parser, validate
from .supervision import Console, supervise


def launch_main(argv=None) -> int:
    """The `fowt launch` command: its exit status, a flag value or file that makes the run
    impossible one line and 2 (commandline.guarded, the one error path)."""
    return guarded(PROG, _launch, list(sys.argv[1:] if argv is None else argv))


def _launch(argv: list[str]) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:       # --help
        return int(exc.code or 0)
    params_file, domain_id = validate(args)
    env = child_env(domain_id, args.discovery_range, transport_name=args.transport)
    children = build_children(args, params_file)
    console = Console()
    if not args.print_commands and transport.domain_in_use(domain_id):
        console.say(f"warning: ROS_DOMAIN_ID={domain_id} already has a DDS participant on this "
                    f"host; a second graph there mixes its topics with this one's: --domain-id "
                    f"{transport.free_domain(domain_id)} is free")
    if args.print_commands:
        print(format_commands(children, env))
        return 0
    console.say(f"mode {args.mode}, {args.duration:g} s, plant {args.plant}, controller "
                f"{args.controller}, ROS_DOMAIN_ID={domain_id}, discovery {args.discovery_range}, "
                f"transport {args.transport}"
                + (f", nodes {','.join(c.name for c in children)}" if args.nodes else "")
                + (f", recording to {args.record}" if args.record else ""))
    return supervise(children, env, args.timeout, Progress(PROG, args.duration, "s simulated", args.quiet))


if __name__ == "__main__":
    sys.exit(launch_main())
