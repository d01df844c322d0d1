// SPDX-License-Identifier: Apache-2.0
// Headless check of the lcm-spy types jar (tests/python/test_lcm_spy_jar.py): decodes every event
// of an LCM log the way lcm-spy does — the class is looked up by the fingerprint the message starts
// with in lcm-spy's own LCMTypeDatabase (which scans the classpath, as lcm-spy does at start-up) —
// and exits 1 when a message has no class in the jar or does not decode.
//
// usage: java -cp lcm.jar:bimproj-lcmtypes.jar:DIR DecodeLog LOG CHANNEL [CHANNEL...]
// Every CHANNEL named must occur in the log and decode; one line per channel goes to stdout.
import java.io.ByteArrayInputStream;
import java.io.DataInputStream;
import java.util.LinkedHashMap;
import java.util.Map;

import lcm.logging.Log;
import lcm.spy.LCMTypeDatabase;

public class DecodeLog {
  public static void main(String[] args) throws Exception {
    if (args.length < 2) {
      System.err.println("usage: DecodeLog LOG CHANNEL [CHANNEL...]");
      System.exit(2);
    }
    LCMTypeDatabase db = new LCMTypeDatabase();
    Map<String, String> decoded = new LinkedHashMap<>();
    int failures = 0;
    Log log = new Log(args[0], "r");
    while (true) {
      Log.Event e;
      try {
        e = log.readNext();
      } catch (java.io.EOFException eof) {
        break;
      }
      if (e.data.length < 8) {
        System.out.println("FAIL " + e.channel + ": " + e.data.length + " bytes, no fingerprint");
        failures++;
        continue;
      }
      long fp = new DataInputStream(new ByteArrayInputStream(e.data)).readLong();
      Class<?> cls = db.getClassByFingerprint(fp);
      if (cls == null) {
        System.out.println("FAIL " + e.channel + ": no class in the jar for fingerprint " + Long.toHexString(fp));
        failures++;
        continue;
      }
      try {
        cls.getConstructor(byte[].class).newInstance((Object) e.data);
      } catch (Exception ex) {
        Throwable c = ex.getCause() != null ? ex.getCause() : ex;
        System.out.println("FAIL " + e.channel + ": " + cls.getName() + " does not decode it: " + c);
        failures++;
        continue;
      }
      decoded.put(e.channel, cls.getName());
    }
    log.close();
    for (int i = 1; i < args.length; i++) {
      String t = decoded.get(args[i]);
      if (t == null) {
        System.out.println("FAIL " + args[i] + ": not decoded");
        failures++;
      } else {
        System.out.println("OK " + args[i] + " " + t);
      }
    }
    System.exit(failures == 0 ? 0 : 1);
  }
}
