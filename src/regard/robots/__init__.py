"""Robot adapters that turn motor frames and behaviour levels into motion and sound.

- :mod:`.base` — :func:`~regard.robots.base.make_robot` from a spec (``sim``, ``pepper:IP``);
- :mod:`.simulated` — the simulated world's robot (default);
- :mod:`.pepper` — SoftBank Pepper over NAOqi (``qi``, imported lazily);
- :mod:`.pepper_gestures` — 000's gesture and utterance ladders as Pepper realises them;
- :mod:`.naoqi_standin` — recording stand-ins of NAOqi's services on loopback, for tests.

The :class:`regard.types.Robot` protocol they implement lives in :mod:`regard.types`.
"""
