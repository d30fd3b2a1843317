"""HDR images as numbers: exposure statistics, tone mapping and PNG previews (no Mitsuba)."""
