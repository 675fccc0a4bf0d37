# hydra/launcher=ray_cluster: Hydra's Ray launcher on an existing Ray cluster (docs/cluster.md).
# hydra.launcher.ray.init.address=ray://HOST:10001 (Ray Client) or HOST:6379 (from a node of
# the cluster; `auto` finds the cluster started on this node).
defaults:
  - ray

ray:
  init:
    address: auto
    # The launcher sets object_store_memory when the key is missing, and ray.init refuses it
    # when it connects to a cluster: the cluster's own store size applies.
    object_store_memory: null
