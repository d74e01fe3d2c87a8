"""The live 3-D view in the browser (viser): one drawing of the scene fed by any source.

- :mod:`hapticsim.viewer.frames`: :class:`ViewFrame`, what is drawn, built from the C++ task state.
- :mod:`hapticsim.viewer.scene`: the one scene drawing (pipes, pad, contact, force arrows, visual rays).
- :mod:`hapticsim.viewer.panel`: read-outs and the live |F_normal| / |F_friction| plot.
- :mod:`hapticsim.viewer.sources`: a demonstration replay, a policy, the scripted controller.
- :mod:`hapticsim.viewer.app`: the server (127.0.0.1 by default) and the playback page.
- :mod:`hapticsim.viewer.teleop_app`: the teleoperation page over a :class:`hapticsim.dci.teleop.TeleopSession`.
- :mod:`hapticsim.viewer.commands`: the ``view`` and ``teleop`` subcommands (the command line's floor).

viser is imported only where a server is made, so the frames, sources and scene geometry work without it.
"""
