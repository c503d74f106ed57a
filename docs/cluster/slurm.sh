{#- Example job-script template for cellsph-report --submit slurm --template docs/cluster/slurm.sh.
    It extends signac-flow's SLURM template: the job name, wall time (-t) and task count
    (--ntasks = the run's MPI ranks) come from each run's directives; edit the account,
    partition and environment lines for your cluster. -#}
{% extends "slurm.sh" %}
{% block header %}
{{- super() }}
#SBATCH --account=my_account
#SBATCH --partition=standard
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%j.out
{% endblock header %}
{% block custom_content %}
# the checkout's environment (scripts/setup.sh made .venv/ and built the plugin on a login node)
# module load gcc
export OMP_NUM_THREADS=1
{% endblock custom_content %}
