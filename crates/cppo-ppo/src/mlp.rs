//! A fully connected network `Linear → act → … → Linear` with hand-written forward, backward
//! and a flat parameter vector, laid out exactly as PyTorch's `nn.Sequential` of `nn.Linear`.

use crate::activation::Activation;
use crate::mat_ref::MatRef;
use crate::matmul::matmul;
use crate::orthogonal_init::orthogonal;
use rand::Rng;

/// Where one `Linear` layer lives in the flat parameter vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinearLayout {
    /// Input features.
    pub inputs: usize,
    /// Output features.
    pub outputs: usize,
    /// Offset of the weight `[outputs, inputs]` (row-major, PyTorch's layout).
    pub weight_offset: usize,
    /// Offset of the bias `[outputs]`.
    pub bias_offset: usize,
}

/// What one forward pass keeps for its backward pass (the hidden activations) plus the
/// backward pass's two gradient buffers. Separate from [`Mlp`] so that several threads can run
/// forward and backward passes over one network's parameters at once, each with its own
/// scratch ([`Mlp::forward_with`], [`Mlp::backward_with`]). Buffers grow to the largest batch
/// seen and are then reused (no allocation per call).
#[derive(Clone, Debug, Default)]
pub struct MlpScratch {
    /// Post-activation output of each hidden layer for the last forward batch.
    hidden: Vec<Vec<f32>>,
    grad_a: Vec<f32>,
    grad_b: Vec<f32>,
    rows: usize,
}

/// Multi-layer perceptron over row-major batches `[rows, features]`.
///
/// Parameters and gradients are two flat `Vec<f32>` of equal length: per layer the weight
/// `[out, in]` then the bias `[out]`. `forward` keeps the hidden activations it needs so that
/// `backward` (called right after, on the same input) can compute the parameter gradients.
#[derive(Clone, Debug)]
pub struct Mlp {
    sizes: Vec<usize>,
    activation: Activation,
    layers: Vec<LinearLayout>,
    params: Vec<f32>,
    grads: Vec<f32>,
    /// Scratch of [`Mlp::forward`] / [`Mlp::backward`] (the single-caller API).
    scratch: MlpScratch,
}

impl Mlp {
    /// A network with layer widths `sizes = [inputs, hidden…, outputs]`, parameters zero.
    ///
    /// Panics if `sizes` has fewer than two entries or a zero width (callers validate configs).
    pub fn new(sizes: &[usize], activation: Activation) -> Self {
        assert!(
            sizes.len() >= 2 && sizes.iter().all(|&s| s > 0),
            "Mlp::new: need at least input and output widths, all positive"
        );
        let mut layers = Vec::with_capacity(sizes.len() - 1);
        let mut offset = 0;
        for w in sizes.windows(2) {
            let (inputs, outputs) = (w[0], w[1]);
            layers.push(LinearLayout {
                inputs,
                outputs,
                weight_offset: offset,
                bias_offset: offset + inputs * outputs,
            });
            offset += inputs * outputs + outputs;
        }
        let mut net = Self {
            sizes: sizes.to_vec(),
            activation,
            layers,
            params: vec![0.0; offset],
            grads: vec![0.0; offset],
            scratch: MlpScratch::default(),
        };
        net.scratch = net.new_scratch();
        net
    }

    /// An empty scratch for [`Mlp::forward_with`] / [`Mlp::backward_with`] on this network.
    pub fn new_scratch(&self) -> MlpScratch {
        MlpScratch {
            hidden: vec![Vec::new(); self.sizes.len() - 2],
            ..MlpScratch::default()
        }
    }

    /// Orthogonal weights (gain `hidden_gain` for hidden layers, `output_gain` for the last) and
    /// zero biases, as CleanRL's `layer_init`.
    pub fn init_orthogonal<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        hidden_gain: f64,
        output_gain: f64,
    ) {
        let last = self.layers.len() - 1;
        for (l, layout) in self.layers.clone().into_iter().enumerate() {
            let gain = if l == last { output_gain } else { hidden_gain };
            let w = &mut self.params
                [layout.weight_offset..layout.weight_offset + layout.inputs * layout.outputs];
            orthogonal(rng, layout.outputs, layout.inputs, gain, w);
            self.params[layout.bias_offset..layout.bias_offset + layout.outputs].fill(0.0);
        }
    }

    /// Layer widths `[inputs, hidden…, outputs]`.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Input features.
    pub fn inputs(&self) -> usize {
        self.sizes[0]
    }

    /// Output features.
    pub fn outputs(&self) -> usize {
        *self.sizes.last().expect("sizes has >= 2 entries")
    }

    /// Hidden activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Layout of each `Linear` layer in the flat vectors.
    pub fn layers(&self) -> &[LinearLayout] {
        &self.layers
    }

    /// Flat parameters.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// Flat parameters, mutable.
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Flat gradients of the last `backward`.
    pub fn grads(&self) -> &[f32] {
        &self.grads
    }

    /// Parameters (mutable) and gradients together, for an optimizer step.
    pub fn params_and_grads_mut(&mut self) -> (&mut [f32], &mut [f32]) {
        (&mut self.params, &mut self.grads)
    }

    /// Forward pass of `rows` inputs `x [rows, inputs]` into `out [rows, outputs]`; keeps the
    /// hidden activations for [`Mlp::backward`].
    pub fn forward(&mut self, x: &[f32], rows: usize, out: &mut [f32]) {
        let mut scratch = std::mem::take(&mut self.scratch);
        self.forward_with(&mut scratch, x, rows, out);
        self.scratch = scratch;
    }

    /// Backward pass after [`Mlp::forward`] on the same `x`: given `d_out = ∂L/∂out
    /// [rows, outputs]`, overwrites the gradients with `∂L/∂θ`.
    pub fn backward(&mut self, x: &[f32], d_out: &[f32]) {
        let mut scratch = std::mem::take(&mut self.scratch);
        let mut grads = std::mem::take(&mut self.grads);
        self.backward_with(&mut scratch, x, d_out, &mut grads);
        self.scratch = scratch;
        self.grads = grads;
    }

    /// [`Mlp::forward`] with the caller's scratch: the parameters are only read.
    pub fn forward_with(&self, scratch: &mut MlpScratch, x: &[f32], rows: usize, out: &mut [f32]) {
        assert!(x.len() >= rows * self.inputs() && out.len() >= rows * self.outputs());
        scratch.ensure_rows(&self.sizes, rows);
        scratch.rows = rows;
        let n_layers = self.layers.len();
        for l in 0..n_layers {
            let layout = self.layers[l];
            let (before, after) = scratch.hidden.split_at_mut(l);
            let input: &[f32] = if l == 0 { x } else { &before[l - 1] };
            let output: &mut [f32] = if l + 1 == n_layers {
                &mut out[..rows * layout.outputs]
            } else {
                &mut after[0][..rows * layout.outputs]
            };
            let bias = &self.params[layout.bias_offset..layout.bias_offset + layout.outputs];
            let weight = &self.params
                [layout.weight_offset..layout.weight_offset + layout.inputs * layout.outputs];
            // z = x Wᵀ + b. The bias is added after the product rather than preloaded into the
            // output (a `copy_from_slice`, i.e. a `memcpy` call, per row cost 4 % of training);
            // `acc + b` rounds exactly as the kernel's `b + acc` did.
            matmul(
                rows,
                layout.outputs,
                layout.inputs,
                MatRef::row_major(input, layout.inputs),
                MatRef::transposed(weight, layout.inputs),
                output,
                false,
            );
            for row in output.chunks_exact_mut(layout.outputs) {
                row.iter_mut().zip(bias).for_each(|(z, &b)| *z += b);
            }
            if l + 1 < n_layers {
                self.activation.apply(output);
            }
        }
    }

    /// [`Mlp::backward`] with the caller's scratch (after [`Mlp::forward_with`] on the same `x`
    /// and scratch), writing `∂L/∂θ` into `grads` (overwritten, the length of the parameters).
    pub fn backward_with(
        &self,
        scratch: &mut MlpScratch,
        x: &[f32],
        d_out: &[f32],
        grads: &mut [f32],
    ) {
        let rows = scratch.rows;
        assert!(x.len() >= rows * self.inputs() && d_out.len() >= rows * self.outputs());
        assert_eq!(
            grads.len(),
            self.params.len(),
            "Mlp::backward_with: gradient length"
        );
        let MlpScratch {
            hidden,
            grad_a: grad_cur,
            grad_b: grad_prev,
            ..
        } = scratch;
        let n_layers = self.layers.len();
        for l in (0..n_layers).rev() {
            let layout = self.layers[l];
            let g: &[f32] = if l + 1 == n_layers {
                &d_out[..rows * layout.outputs]
            } else {
                &grad_cur[..rows * layout.outputs]
            };
            let input: &[f32] = if l == 0 { x } else { &hidden[l - 1] };
            let (w_off, b_off) = (layout.weight_offset, layout.bias_offset);
            let n_w = layout.inputs * layout.outputs;
            // dW = gᵀ x
            matmul(
                layout.outputs,
                layout.inputs,
                rows,
                MatRef::transposed(g, layout.outputs),
                MatRef::row_major(input, layout.inputs),
                &mut grads[w_off..w_off + n_w],
                false,
            );
            let db = &mut grads[b_off..b_off + layout.outputs];
            db.fill(0.0);
            for row in g.chunks_exact(layout.outputs) {
                db.iter_mut().zip(row).for_each(|(d, &v)| *d += v);
            }
            if l > 0 {
                // g_prev = (g W) ⊙ act'(h)
                let weight = &self.params[w_off..w_off + n_w];
                let prev = &mut grad_prev[..rows * layout.inputs];
                matmul(
                    rows,
                    layout.inputs,
                    layout.outputs,
                    MatRef::row_major(g, layout.outputs),
                    MatRef::row_major(weight, layout.inputs),
                    prev,
                    false,
                );
                self.activation
                    .backprop(&hidden[l - 1][..rows * layout.inputs], prev);
                std::mem::swap(grad_cur, grad_prev);
            }
        }
    }
}

impl MlpScratch {
    fn ensure_rows(&mut self, sizes: &[usize], rows: usize) {
        // A default scratch learns the network's depth here.
        self.hidden.resize(sizes.len() - 2, Vec::new());
        for (h, buf) in self.hidden.iter_mut().enumerate() {
            let need = rows * sizes[h + 1];
            if buf.len() < need {
                buf.resize(need, 0.0);
            }
        }
        let widest = sizes.iter().copied().max().unwrap_or(0);
        for buf in [&mut self.grad_a, &mut self.grad_b] {
            if buf.len() < rows * widest {
                buf.resize(rows * widest, 0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Loss L = Σ c ⊙ out with fixed random c, so ∂L/∂out = c.
    fn loss(net: &mut Mlp, x: &[f32], rows: usize, c: &[f32]) -> f64 {
        let mut out = vec![0.0; rows * net.outputs()];
        net.forward(x, rows, &mut out);
        out.iter().zip(c).map(|(&o, &c)| o as f64 * c as f64).sum()
    }

    fn check_gradients(activation: Activation, sizes: &[usize]) {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let mut net = Mlp::new(sizes, activation);
        net.init_orthogonal(&mut rng, 2f64.sqrt(), 1.0);
        // Non-zero biases so their gradients are exercised through the activation.
        for p in net.params_mut().iter_mut() {
            *p += rng.gen_range(-0.1..0.1);
        }
        let rows = 6;
        let x: Vec<f32> = (0..rows * sizes[0])
            .map(|_| rng.gen_range(-1.0..1.0))
            .collect();
        let c: Vec<f32> = (0..rows * net.outputs())
            .map(|_| rng.gen_range(-1.0..1.0))
            .collect();
        loss(&mut net, &x, rows, &c);
        net.backward(&x, &c);
        let analytic = net.grads().to_vec();
        let h = 1e-2f32;
        let centre = loss(&mut net, &x, rows, &c);
        let mut worst = 0.0f64;
        let mut skipped = 0;
        for (i, &expected) in analytic.iter().enumerate() {
            let orig = net.params()[i];
            net.params_mut()[i] = orig + h;
            let up = loss(&mut net, &x, rows, &c);
            net.params_mut()[i] = orig - h;
            let down = loss(&mut net, &x, rows, &c);
            net.params_mut()[i] = orig;
            let numeric = (up - down) / (2.0 * h as f64);
            // ReLU: a step that crosses a kink makes the one-sided slopes disagree; the central
            // difference is then meaningless, so such parameters are skipped (and counted).
            let forward = (up - centre) / h as f64;
            let backward = (centre - down) / h as f64;
            if activation == Activation::Relu
                && (forward - backward).abs() > 1e-2 * (1.0 + forward.abs())
            {
                skipped += 1;
                continue;
            }
            let err = (numeric - expected as f64).abs() / (1.0 + numeric.abs());
            worst = worst.max(err);
        }
        assert!(
            worst < 2e-3,
            "{activation:?} {sizes:?}: worst relative error {worst}"
        );
        assert!(
            skipped * 10 < net.params().len(),
            "{skipped} parameters skipped"
        );
    }

    #[test]
    fn tanh_gradients_match_finite_differences() {
        check_gradients(Activation::Tanh, &[7, 9, 4]);
        check_gradients(Activation::Tanh, &[5, 8, 6, 1]);
    }

    #[test]
    fn relu_gradients_match_finite_differences() {
        check_gradients(Activation::Relu, &[7, 9, 3]);
    }

    #[test]
    fn layout_is_pytorch_linear_order() {
        let net = Mlp::new(&[3, 4, 2], Activation::Tanh);
        let l = net.layers();
        assert_eq!(
            l[0],
            LinearLayout {
                inputs: 3,
                outputs: 4,
                weight_offset: 0,
                bias_offset: 12
            }
        );
        assert_eq!(
            l[1],
            LinearLayout {
                inputs: 4,
                outputs: 2,
                weight_offset: 16,
                bias_offset: 24
            }
        );
        assert_eq!(net.params().len(), 26);
    }

    #[test]
    fn batch_rows_are_independent() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut net = Mlp::new(&[4, 16, 3], Activation::Tanh);
        net.init_orthogonal(&mut rng, 2f64.sqrt(), 0.5);
        let x: Vec<f32> = (0..8 * 4).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut all = vec![0.0; 8 * 3];
        net.forward(&x, 8, &mut all);
        let mut one = vec![0.0; 3];
        net.forward(&x[12..16], 1, &mut one);
        for (a, b) in one.iter().zip(&all[9..12]) {
            assert!((a - b).abs() < 1e-6);
        }
    }
}
