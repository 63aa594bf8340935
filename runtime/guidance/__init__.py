"""Route guidance: what the person navigating hears and feels.

* :mod:`runtime.guidance.config`: :class:`GuidanceConfig`, the NavCog / Wayfindr defaults, and the
  venue's optional ``guidance.yaml`` overrides.
* :mod:`runtime.guidance.engine`: :class:`GuidanceEngine`, poses + map matches -> GuidanceEvent.
* :mod:`runtime.guidance.progress`: where the walker is along the route; off-route test.
* :mod:`runtime.guidance.turns`: the 6 m / 2 m turn prompts, combined when turns are close.
* :mod:`runtime.guidance.phrases`: every sentence the navigator says, apart from turn wording.
* :mod:`runtime.guidance.wording`: the turn wording shared with ``arianna route`` and the TUI.
* :mod:`runtime.guidance.haptics`: Android vibration patterns.
* :mod:`runtime.guidance.earcons`: the short sounds in front of every spoken message.
* :mod:`runtime.guidance.speech`: espeak-ng text to speech and WAV playback.
"""
