"""User models: movement spaces, reaching regions and per-user profiles (SQLite store in :mod:`.store`)."""
