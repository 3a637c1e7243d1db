"""Studies made of many runs, and what they write.

- :mod:`msvctl.studies.paper`, :mod:`msvctl.studies.report`: the letter's comparison and its
  report (:mod:`msvctl.studies.letter`: the letter's figures and labels);
- :mod:`msvctl.studies.seatable`: the sea table; :mod:`msvctl.studies.campaign`: Monte-Carlo
  campaigns; :mod:`msvctl.studies.bench`: explicit against online MPC;
- :mod:`msvctl.studies.plots`: the figures.
"""
