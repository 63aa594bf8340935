"""Route guidance: what the person navigating hears and feels.

* :mod:`runtime.guidance.config`: :class:`GuidanceConfig`, the NavCog / Wayfindr defaults.
* :mod:`runtime.guidance.engine`: :class:`GuidanceEngine`, poses + map matches -> GuidanceEvent.
* :mod:`runtime.guidance.haptics`: Android vibration patterns.
* :mod:`runtime.guidance.earcons`: the short sounds in front of every spoken message.
* :mod:`runtime.guidance.speech`: espeak-ng text to speech and WAV playback.
* :mod:`runtime.guidance.wording`: the turn wording shared with the authoring tools.
"""
