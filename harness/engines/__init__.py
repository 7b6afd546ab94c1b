"""The engines a case runs in, besides the reference: what each provides
(``protocol``), how a program is run and ended (``process``), what its runs give
(``dumps``), LIGGGHTS stock and with the add-on (``liggghts/``, its C++ add-on in
``liggghts/addon/``), LAMMPS (``lammps/``), any program through the exec protocol
(``exec_engine``), the wear post-processor for codes without a wear model
(``postprocess``), the reference as an engine (``reference``) and the engines by name
(``registry``, on top of all of them)."""
