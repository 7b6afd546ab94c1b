"""``attrition codes``: how two production codes differ on the same scene, attributed
switch by switch to the dialect of the contact model (``runs``), and its report
(``report``: tables, JSON and the files; ``plots``; ``text``, the numbers as text)."""
