"""Mitsuba 3 adaptors: the variant, scene building, sensors, integrators (path, BDPT), renders of camera images and probes, ray casts, panoramas and the window-portal emitter."""
