"""Human-robot interaction: speech grammar and recogniser, text-to-speech, pointing, posture."""
