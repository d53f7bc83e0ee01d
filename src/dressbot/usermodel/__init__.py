"""User models: Figueiredo-Jain GMM movement spaces, reaching regions and user profiles (seed 003).

Notation (seed 003, §III-B): joint m of an upper body observed over N frames gives samples
``J^m = {J_1^m ... J_N^m}`` (3-D positions in the robot frame [m]); its movement space is the mixture
``p(J^m) = sum_k pi_k^m N(J^m | mu_k^m, Sigma_k^m)`` with K^m components chosen by the Figueiredo-Jain
MML criterion; pi_k^m is the flexibility weight of component k.
"""

from dressbot.usermodel.fj_gmm import FigueiredoJainGMM
from dressbot.usermodel.regions import Region, RegionChoice, choose_component, component_regions

__all__ = ["FigueiredoJainGMM", "Region", "RegionChoice", "choose_component", "component_regions"]
