# The Open MPI communicator (docs/distributed.md); only this target sees MPI.
apprentice_add_module(mpi
  SOURCES
    mpi_communicator.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt MPI::MPI_CXX)
