"""Actor-critic agents, registered in the ``rbplatform.agents`` entry-point group.

An agent factory is called as ``factory(observation_spec, action_spec, **options) -> ActorCritic``; the
returned pair of torchrl modules reads observation keys from a tensordict and writes ``logits``, ``action``,
``sample_log_prob`` (policy) and ``state_value`` (critic). Agents read the bolts' automaton state from
``automaton_onehot`` when the environment has one (see :class:`rbplatform.transform.BoltTransform`).

>>> from rbplatform import plugins
>>> env = plugins.load("envs", "corridor")("corridor-4", num_envs=2)    # the template plugin's corridor
>>> agent = plugins.load("agents", "mlp")(env.observation_spec, env.action_spec)
>>> agent.policy(env.reset())["action"].shape
torch.Size([2])
"""

from rbplatform.agents.base import ActorCritic, build_actor_critic

__all__ = ["ActorCritic", "build_actor_critic"]
