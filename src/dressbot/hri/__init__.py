"""Human-robot interaction: speech grammar and recogniser, spoken feedback, pointing and posture."""
