import java.io.File;
import java.util.Locale;

import no.ntnu.ihb.fmi4j.importer.fmi2.CoSimulationSlave;
import no.ntnu.ihb.fmi4j.importer.fmi2.Fmu;

/**
 * The planner, plant and controller FMUs under FMI4j, in the project's Gauss-Seidel order
 * (planner, plant, then the direct-feedthrough controller), with time added up as t += h as
 * many Java masters do. Each FMU keeps its default parameters. Outputs are exchanged once in
 * Initialization Mode; then each row prints t and the tip position after the exchange.
 *
 * usage: GaussSeidel STEPS H PLANNER.fmu CONTROLLER.fmu PLANT.fmu
 */
public final class GaussSeidel {
    private static long[] refs(CoSimulationSlave slave, String vector, int n) {
        long[] refs = new long[n];
        for (int i = 0; i < n; ++i) refs[i] = slave.getModelDescription().getValueReference(vector + "[" + (i + 1) + "]");
        return refs;
    }

    private static double[] read(CoSimulationSlave slave, long[] refs) {
        double[] values = new double[refs.length];
        check(slave.readReal(refs, values).toString(), slave, "readReal");
        return values;
    }

    private static void write(CoSimulationSlave slave, long[] refs, double[] values) {
        check(slave.writeReal(refs, values).toString(), slave, "writeReal");
    }

    private static void check(String status, CoSimulationSlave slave, String what) {
        if (!status.equals("OK")) throw new IllegalStateException(what + " of " + slave.getInstanceName() + ": " + status);
    }

    private static void check(boolean ok, CoSimulationSlave slave, String what) {
        if (!ok) throw new IllegalStateException(what + " of " + slave.getInstanceName() + ": " + slave.getLastStatus());
    }

    public static void main(String[] args) throws Exception {
        int steps = Integer.parseInt(args[0]);
        double h = Double.parseDouble(args[1]);
        Fmu[] fmus = {Fmu.from(new File(args[2])), Fmu.from(new File(args[3])), Fmu.from(new File(args[4]))};
        CoSimulationSlave planner = fmus[0].asCoSimulationFmu().newInstance("planner");
        CoSimulationSlave controller = fmus[1].asCoSimulationFmu().newInstance("controller");
        CoSimulationSlave plant = fmus[2].asCoSimulationFmu().newInstance("plant");
        CoSimulationSlave[] order = {planner, plant, controller};

        String[] plannerOut = {"p_ref", "v_ref"}, plantOut = {"p", "q", "qd"};
        long[][] fromPlanner = new long[2][], toControllerA = new long[2][];
        long[][] fromPlant = new long[3][], toControllerB = new long[3][];
        for (int i = 0; i < 2; ++i) {
            fromPlanner[i] = refs(planner, plannerOut[i], 3);
            toControllerA[i] = refs(controller, plannerOut[i], 3);
        }
        for (int i = 0; i < 3; ++i) {
            fromPlant[i] = refs(plant, plantOut[i], 3);
            toControllerB[i] = refs(controller, plantOut[i], 3);
        }
        long[] tauOut = refs(controller, "tau", 3), tauIn = refs(plant, "tau", 3), tip = refs(plant, "p", 3);

        for (CoSimulationSlave slave : order) check(slave.setupExperiment(0.0, steps * h, 0.0), slave, "setupExperiment");
        for (CoSimulationSlave slave : order) check(slave.enterInitializationMode(), slave, "enterInitializationMode");
        Runnable exchange = () -> {
            for (int i = 0; i < 2; ++i) write(controller, toControllerA[i], read(planner, fromPlanner[i]));
            for (int i = 0; i < 3; ++i) write(controller, toControllerB[i], read(plant, fromPlant[i]));
            write(plant, tauIn, read(controller, tauOut));
        };
        exchange.run();
        for (CoSimulationSlave slave : order) check(slave.exitInitializationMode(), slave, "exitInitializationMode");

        double t = 0.0;
        StringBuilder out = new StringBuilder();
        for (int k = 0; k <= steps; ++k) {
            exchange.run();
            double[] p = read(plant, tip);
            out.append(String.format(Locale.ROOT, "%.17g %.17g %.17g %.17g%n", t, p[0], p[1], p[2]));
            if (k == steps) break;
            for (CoSimulationSlave slave : order) check(slave.doStep(t, h), slave, "doStep");
            t += h;
        }
        System.out.print(out);
        for (CoSimulationSlave slave : order) {
            slave.terminate();
            slave.close();
        }
        for (Fmu fmu : fmus) fmu.close();
    }
}
