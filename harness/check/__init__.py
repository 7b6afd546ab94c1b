"""``attrition check``: a production engine against the reference. One case sample by
sample (``compare``), many cases (``batch``), ensembles of small members in one process
(``ensemble``), sweeps member by member (``sweeps``), their reports (``report``), the
``liggghts-3.8`` expected values (``expect``) and the LIGGGHTS runners of
``attrition accuracy`` (``accuracy``)."""
