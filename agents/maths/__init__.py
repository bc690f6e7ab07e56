"""The learners' maths as small pure functions, one topic a module.

``returns`` (discounted returns and their vector-Jacobian product), ``losses`` (the policy-gradient
and A2C losses), ``optimizers`` (Adam, SGD and TensorFlow's clipped RMSProp, as functions whose
Jacobians the meta-gradient uses), ``samples`` (the practice and match samples a meta-gradient is
computed on), ``autodiff`` (what both meta-gradients share: gradients at given parameters,
forward mode, the rewards' graph), ``reinforce_meta_gradient`` and ``a2c_meta_gradient`` (the
paper's gradient of the match loss through one practice update, for each learner).

Notation follows the paper ("How Should an Agent Practice?", section "Algorithm for learning
practice rewards"): θ' are the policy parameters before a practice update and θ'' after it; η the
practice reward's parameters; r^in_η the practice (intrinsic) reward, G^in its return; N practice
samples, M match samples. Time-indexed arrays are named ``r_t``, ``discount_t``, ... as in rlax.
"""
