"""The four dressing systems, one package each: glove (seed 000), tshirt (001), shoe (002), jacket (003)."""
