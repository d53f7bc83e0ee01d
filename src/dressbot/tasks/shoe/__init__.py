"""Personalised shoe-fitting assistant (seed 002): decision module, motion, personalisation, study."""
