# Sourced by the scripts that start MPI jobs. Open MPI refuses to run as root
# unless told so (containers and CI run as root); oversubscription lets a
# workstation run more ranks than it has cores.
export OMPI_ALLOW_RUN_AS_ROOT=1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
